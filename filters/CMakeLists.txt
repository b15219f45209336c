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
target_include_directories(vnmpc_filters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vnmpc_filters PUBLIC vnmpc::model Eigen3::Eigen nlohmann_json::nlohmann_json Boost::boost)
