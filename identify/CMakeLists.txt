# SIVIA with forward-backward contractors and the Ceres least-squares fit.
add_library(vnmpc_identify STATIC
  idm_data.cpp
  sivia.cpp
  polytope_hull.cpp
  lsmi.cpp
  output_error.cpp
  integral_rows.cpp
  coverage.cpp
)
add_library(vnmpc::identify ALIAS vnmpc_identify)
target_include_directories(vnmpc_identify PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include>)
set_target_properties(vnmpc_identify PROPERTIES EXPORT_NAME identify)
target_link_libraries(vnmpc_identify PUBLIC vnmpc::model vnmpc::filters Ceres::ceres TBB::tbb)
