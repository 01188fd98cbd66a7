cmake_minimum_required(VERSION 3.25)
project(rlc VERSION 0.1.0 LANGUAGES CXX)

# Robust limit cycles for legged locomotion on unknown terrain (Dai & Tedrake, CDC 2012).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Debug, Release or RelWithDebInfo" FORCE)
endif()

option(RLC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RLC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RLC_BUILD_BENCHMARKS "Build the Google Benchmark programs (libbenchmark-dev)" ON)
option(RLC_WITH_POSTGRESQL "The PostgreSQL job store (libpq); without it only SQLite stores open" ON)
option(RLC_BUILD_PYTHON "The Python package in build/<flavour>/python (pybind11)" ON)
option(RLC_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; scripts/fuzz.sh)" OFF)

# The libraries are static and position-independent: the rlc binary and the Python module link
# them in whole (nothing to find at run time), and an installed copy serves other projects' static
# or shared builds alike (cmake/rlcConfig.cmake.in finds what they link).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

# Warnings apply to the project's own code only; system headers (Eigen, Ipopt) are included as SYSTEM.
add_library(rlc_warnings INTERFACE)
target_compile_options(rlc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(RLC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RLC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RLC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Every library is instrumented for coverage and the sanitizers; only the fuzz targets link
  # libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(RLC_BUILD_TESTS)
  enable_testing()  # before the subdirectories, some of which register their own tests
endif()

add_subdirectory(common)
add_subdirectory(models)
add_subdirectory(solver)
add_subdirectory(server)
# Not in the instrumented builds: a module built with the sanitizers loads only into a process
# that has them.
if(RLC_BUILD_PYTHON AND NOT RLC_SANITIZE AND NOT RLC_FUZZ)
  add_subdirectory(python)
endif()
include(cmake/install.cmake)

if(RLC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(RLC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(RLC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
