# Validated NMPC (branch and prune over input intervals, interval cost),
# the point-model baseline (NLopt) and the closed loop on a simulated plant.
add_library(vnmpc_nmpc STATIC
  nmpc_problem.cpp
  point_prediction.cpp
  baseline_nmpc.cpp
  validated_nmpc.cpp
  closed_loop.cpp
)
add_library(vnmpc::nmpc ALIAS vnmpc_nmpc)
target_include_directories(vnmpc_nmpc PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include>)
set_target_properties(vnmpc_nmpc PROPERTIES EXPORT_NAME nmpc)
target_link_libraries(vnmpc_nmpc PUBLIC vnmpc::model Boost::boost NLopt::nlopt TBB::tbb)
