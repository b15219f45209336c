# An application built against an installed vnmpc:
#   cmake -S examples/closed_loop -B build-example -DCMAKE_PREFIX_PATH=<vnmpc prefix>
cmake_minimum_required(VERSION 3.25)
project(vnmpc_example_closed_loop LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# The interval arithmetic's rounding assumes no FMA contraction (see model/internal/rounding.h).
add_compile_options(-ffp-contract=off -fno-fast-math)
find_package(vnmpc REQUIRED)
add_executable(closed_loop main.cpp)
target_link_libraries(closed_loop PRIVATE vnmpc::nmpc)
target_compile_definitions(closed_loop PRIVATE VNMPC_DATA_DIR="${vnmpc_DATA_DIR}")
