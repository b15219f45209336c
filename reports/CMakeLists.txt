# Reports (Markdown/CSV/JSON tables, PNG plots) and the vnmpc command-line program.
add_library(vnmpc_reports STATIC
  output_files.cpp
  tables.cpp
  plot.cpp
  control_report.cpp
  coverage_report.cpp
  identification.cpp
)
add_library(vnmpc::reports ALIAS vnmpc_reports)
target_include_directories(vnmpc_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vnmpc_reports PUBLIC vnmpc::model vnmpc::filters vnmpc::identify vnmpc::nmpc
  nlohmann_json::nlohmann_json vnmpc::opencv)

add_executable(vnmpc
  cli/main.cpp
  cli/cli_common.cpp
  cli/cmd_demo.cpp
  cli/cmd_simulate.cpp
  cli/cmd_bench.cpp
  cli/cmd_filter.cpp
  cli/cmd_generate.cpp
  cli/cmd_identify.cpp
  cli/cmd_control.cpp
  cli/cmd_coverage.cpp
  cli/bench_control.cpp
)
target_compile_definitions(vnmpc PRIVATE VNMPC_VERSION="${PROJECT_VERSION}"
  VNMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(vnmpc PRIVATE vnmpc::reports CLI11::CLI11 nlohmann_json::nlohmann_json)
