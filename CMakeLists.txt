cmake_minimum_required(VERSION 3.25)
project(vnmpc VERSION 0.1.0 DESCRIPTION "Guaranteed identification and validated NMPC" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VNMPC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VNMPC_BUILD_TESTS "Build the tests" ON)
option(VNMPC_BUILD_BENCHMARKS "Build the Google Benchmark programs and the -O0 oracle variant" ON)

# Rigour: interval rounding assumes IEEE binary64 round-to-nearest without contraction into FMA
# and without fast-math reassociation (model/internal/rounding.h).
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off -fno-fast-math)
# GCC 12 reports false -Wrestrict positives inside std::string concatenation (GCC PR 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(VNMPC_SANITIZE)
  # Under ASan, Eigen switches to its hand-made aligned allocator (Eigen/src/Core/util/Memory.h
  # tests __SANITIZE_ADDRESS__), while the uninstrumented libceres instantiates the same inline
  # templates with plain malloc: the two can be mixed at link time (an ODR mismatch, seen as a
  # heap-buffer-overflow in handmade_aligned_free). glibc's malloc is 16-byte aligned on x86-64, so
  # tell Eigen, and both sides agree.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: Debian packages only, nothing is downloaded.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
# OpenCV: Debian's headless -dev packages (core, imgproc, imgcodecs) ship no CMake config file;
# only libopencv-dev (the whole desktop stack) does. Import the three libraries directly.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(vnmpc_opencv INTERFACE)
foreach(component core imgproc imgcodecs)
  find_library(OpenCV_${component}_LIBRARY opencv_${component} REQUIRED)
  target_link_libraries(vnmpc_opencv INTERFACE ${OpenCV_${component}_LIBRARY})
endforeach()
target_include_directories(vnmpc_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIR})
add_library(vnmpc::opencv ALIAS vnmpc_opencv)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)

add_subdirectory(model)
add_subdirectory(filters)
add_subdirectory(identify)
add_subdirectory(nmpc)
add_subdirectory(reports)

# Installation: the libraries, their headers, a CMake package (find_package(vnmpc) gives
# vnmpc::model, vnmpc::filters, vnmpc::identify, vnmpc::nmpc), the program and the bundled data.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS vnmpc_model vnmpc_filters vnmpc_identify vnmpc_nmpc EXPORT vnmpcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS vnmpc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir model model/internal filters identify identify/internal nmpc)
  file(GLOB headers ${PROJECT_SOURCE_DIR}/${dir}/*.h)
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${dir})
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vnmpc/data)
install(EXPORT vnmpcTargets NAMESPACE vnmpc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vnmpc)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vnmpcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/vnmpcConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vnmpc)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vnmpcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vnmpcConfig.cmake ${PROJECT_BINARY_DIR}/vnmpcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vnmpc)

if(VNMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
