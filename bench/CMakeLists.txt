# Google Benchmark programs. Speed is measured here and recorded in BENCHMARKS.md (with the
# command and the machine), never asserted by timed unit tests.

find_package(benchmark REQUIRED)

add_executable(rlc_bench simulate_bench.cc)
target_link_libraries(rlc_bench PRIVATE rlc_solver benchmark::benchmark benchmark::benchmark_main
                                        rlc_warnings)
target_compile_definitions(rlc_bench PRIVATE RLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
