# A project outside rlc's tree, built against an installed rlc (tests/install/check.sh).
cmake_minimum_required(VERSION 3.25)
project(rlc_consumer LANGUAGES CXX)
find_package(rlc 0.1 REQUIRED)
add_executable(rlc_consumer main.cc)
target_link_libraries(rlc_consumer PRIVATE rlc::solver)
