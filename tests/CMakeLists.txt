find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

find_library(MPFI_LIBRARY mpfi REQUIRED)
find_library(MPFR_LIBRARY mpfr REQUIRED)
find_library(GMP_LIBRARY gmp REQUIRED)

function(vnmpc_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

vnmpc_test(interval_test SOURCES model/interval_test.cpp LIBS vnmpc::model)
vnmpc_test(taylor_evaluator_test SOURCES model/taylor_evaluator_test.cpp LIBS vnmpc::model)
vnmpc_test(parameter_set_test SOURCES model/parameter_set_test.cpp LIBS vnmpc::model)
vnmpc_test(csv_table_test SOURCES filters/csv_table_test.cpp LIBS vnmpc::filters)
vnmpc_test(butterworth_test SOURCES filters/butterworth_test.cpp LIBS vnmpc::filters nlohmann_json::nlohmann_json)
target_compile_definitions(butterworth_test PRIVATE VNMPC_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/filters/fixtures")
vnmpc_test(derivative_pipeline_test SOURCES filters/derivative_pipeline_test.cpp LIBS vnmpc::filters)
target_compile_definitions(derivative_pipeline_test PRIVATE VNMPC_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
vnmpc_test(synthetic_plant_test SOURCES filters/synthetic_plant_test.cpp LIBS vnmpc::filters)
vnmpc_test(identify_test SOURCES identify/identify_test.cpp LIBS vnmpc::identify)
target_compile_definitions(identify_test PRIVATE VNMPC_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
vnmpc_test(plot_test SOURCES reports/plot_test.cpp LIBS vnmpc::reports)
vnmpc_test(remez_test SOURCES filters/remez_test.cpp LIBS vnmpc::filters nlohmann_json::nlohmann_json)
target_compile_definitions(remez_test PRIVATE VNMPC_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/filters/fixtures")

# The soundness test prints its sample counts; it is one ctest entry so the figures stay together.
add_executable(validated_integrator_test model/validated_integrator_test.cpp)
target_link_libraries(validated_integrator_test PRIVATE vnmpc::model GTest::gtest GTest::gtest_main)
add_test(NAME validated_integrator COMMAND validated_integrator_test)
set_tests_properties(validated_integrator PROPERTIES LABELS soundness TIMEOUT 1200)

# The MPFI oracle test, twice: against the library at -O3 (the normal build) and against a copy
# of the interval sources compiled at -O0, so correctness cannot depend on optimisation.
add_library(vnmpc_model_O0 STATIC ${VNMPC_MODEL_SOURCES})
target_include_directories(vnmpc_model_O0 PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vnmpc_model_O0 PUBLIC Eigen3::Eigen Boost::boost nlohmann_json::nlohmann_json)
target_compile_options(vnmpc_model_O0 PRIVATE -O0)

foreach(variant O3 O0)
  if(variant STREQUAL "O3")
    set(lib vnmpc::model)
  else()
    set(lib vnmpc_model_O0)
  endif()
  add_executable(interval_oracle_test_${variant} model/interval_oracle_test.cpp)
  target_link_libraries(interval_oracle_test_${variant} PRIVATE ${lib} ${MPFI_LIBRARY}
    ${MPFR_LIBRARY} ${GMP_LIBRARY} GTest::gtest GTest::gtest_main)
  if(variant STREQUAL "O0")
    target_compile_options(interval_oracle_test_${variant} PRIVATE -O0)
  endif()
  add_test(NAME interval_oracle_${variant} COMMAND interval_oracle_test_${variant})
  set_tests_properties(interval_oracle_${variant} PROPERTIES LABELS oracle)
endforeach()

add_executable(interval_benchmark benchmarks/interval_benchmark.cpp)
target_link_libraries(interval_benchmark PRIVATE vnmpc::model Boost::boost benchmark::benchmark)

add_executable(filters_benchmark benchmarks/filters_benchmark.cpp)
target_link_libraries(filters_benchmark PRIVATE vnmpc::filters benchmark::benchmark)

add_subdirectory(cli)
