# Recordings (strict CSV), zero-phase Butterworth and Parks-McClellan differentiators.
add_library(vnmpc_filters STATIC
  csv_table.cpp
  butterworth.cpp
  remez.cpp
  recording.cpp
  derivative_pipeline.cpp
  synthetic_plant.cpp
)
add_library(vnmpc::filters ALIAS vnmpc_filters)
target_include_directories(vnmpc_filters PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include>)
set_target_properties(vnmpc_filters PROPERTIES EXPORT_NAME filters)
target_link_libraries(vnmpc_filters PUBLIC vnmpc::model Eigen3::Eigen nlohmann_json::nlohmann_json Boost::boost)
