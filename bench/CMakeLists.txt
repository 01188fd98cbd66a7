# Google Benchmark programs. Speed is measured here and recorded in BENCHMARKS.md (with the
# command and the machine), never asserted by timed unit tests.

find_package(benchmark REQUIRED)

add_executable(rlc_bench simulate_bench.cc)
target_link_libraries(rlc_bench PRIVATE rlc_solver benchmark::benchmark benchmark::benchmark_main
                                        rlc_warnings)
target_compile_definitions(rlc_bench PRIVATE RLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The job stores' claim latency (SQLite, and PostgreSQL when RLC_TEST_POSTGRES_URL names a server);
# it needs libpq, so it is built with PostgreSQL only.
if(RLC_WITH_POSTGRESQL)
  add_executable(rlc_store_bench store_bench.cc)
  target_link_libraries(rlc_store_bench PRIVATE rlc_store rlc_cli benchmark::benchmark
                                                benchmark::benchmark_main rlc_warnings)
  find_package(PostgreSQL REQUIRED)
  target_link_libraries(rlc_store_bench PRIVATE PostgreSQL::PostgreSQL)
endif()
