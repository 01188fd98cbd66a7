# GoogleTest suites, one executable per area. Included from the top level under
# if(RLC_BUILD_TESTS) enable_testing().
#
# Tests whose GoogleTest suite name ends in "SlowTest" (more than about 20 s in Release) get the
# ctest label "slow"; the sanitizer run excludes that label (ctest --label-exclude slow).

find_package(GTest REQUIRED)
include(GoogleTest)

# rlc_add_test(NAME [SLOW_SHARDS n] LIBS lib...): tests/NAME.cc linked with the given libraries.
# SLOW_SHARDS splits the slow suites into n ctest tests (GoogleTest's sharding), for slow suites of
# independent tests that would otherwise be the whole run's longest path.
function(rlc_add_test name)
  cmake_parse_arguments(ARG "" "SLOW_SHARDS" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main rlc_warnings)
  target_compile_definitions(${name} PRIVATE RLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Discovery runs at ctest time, so that a build (also the sanitizer build) never runs tests.
  gtest_discover_tests(${name}
    TEST_FILTER "-*SlowTest.*"
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60)
  # The slow suites run as one ctest test per executable, so that a suite's SetUpTestSuite (a
  # solve of tens of seconds) runs once, not once per test in a process of its own.
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cc source)
  string(FIND "${source}" "SlowTest" has_slow)
  if(has_slow GREATER -1 AND ARG_SLOW_SHARDS)
    math(EXPR last "${ARG_SLOW_SHARDS} - 1")
    foreach(shard RANGE ${last})
      add_test(NAME ${name}.slow.${shard} COMMAND ${name} --gtest_filter=*SlowTest.*)
      set_tests_properties(${name}.slow.${shard} PROPERTIES LABELS slow
        ENVIRONMENT "GTEST_TOTAL_SHARDS=${ARG_SLOW_SHARDS};GTEST_SHARD_INDEX=${shard}")
    endforeach()
  elseif(has_slow GREATER -1)
    add_test(NAME ${name}.slow COMMAND ${name} --gtest_filter=*SlowTest.*)
    set_tests_properties(${name}.slow PROPERTIES LABELS slow)
  endif()
endfunction()

rlc_add_test(symmetric_jet_test LIBS rlc_models)
rlc_add_test(model_derivatives_test LIBS rlc_solver)
rlc_add_test(planar_robot_test LIBS rlc_solver)
rlc_add_test(nominal_gait_test LIBS rlc_solver)
rlc_add_test(compass_gait_test LIBS rlc_solver)
rlc_add_test(json_input_test LIBS rlc_solver)
rlc_add_test(ipopt_options_test LIBS rlc_solver)
rlc_add_test(ipopt_solver_test LIBS rlc_solver)
rlc_add_test(second_order_test LIBS rlc_solver)
rlc_add_test(npz_test LIBS rlc_common)
rlc_add_test(terrain_test LIBS rlc_solver)
rlc_add_test(passive_gait_test LIBS rlc_solver)
rlc_add_test(periodic_lqr_test LIBS rlc_solver)
rlc_add_test(simulator_test LIBS rlc_solver)
rlc_add_test(fall_criteria_test LIBS rlc_solver)
rlc_add_test(verdict_test LIBS rlc_solver)
rlc_add_test(cli_test LIBS rlc_cli)

# cli_test also runs the real binary once.
add_dependencies(cli_test rlc)
target_compile_definitions(cli_test PRIVATE RLC_BINARY="$<TARGET_FILE:rlc>" RLC_VERSION="${PROJECT_VERSION}")
rlc_add_test(robust_cycle_test LIBS rlc_solver)

# The HTTP API in process, over a real SQLite file (the test also reads the file directly).
find_package(SQLite3 REQUIRED)
rlc_add_test(api_test LIBS rlc_api SQLite::SQLite3)
rlc_add_test(access_policy_test LIBS rlc_api)

# The service end to end: the real binary (serve, worker, solve, simulate) on a free loopback port.
# On PostgreSQL too (a schema of the server RLC_TEST_POSTGRES_URL names; skipped without one).
# Built with PostgreSQL only (its PostgreSQL cases need libpq).
if(RLC_WITH_POSTGRESQL)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  find_package(PostgreSQL REQUIRED)
  rlc_add_test(service_test SLOW_SHARDS 2 LIBS PkgConfig::HTTPLIB nlohmann_json::nlohmann_json SQLite::SQLite3
    PostgreSQL::PostgreSQL Threads::Threads)
  add_dependencies(service_test rlc)
  target_compile_definitions(service_test PRIVATE RLC_BINARY="$<TARGET_FILE:rlc>")
  target_include_directories(service_test PRIVATE ${PROJECT_SOURCE_DIR})  # common/sanitizers.h
endif()
rlc_add_test(slip_test LIBS rlc_solver)

# The installed package (cmake --install) built into an outside project with find_package(rlc)
# and with pkg-config. Not under the sanitizers: the outside project is built without them.
if(NOT RLC_SANITIZE AND NOT RLC_FUZZ)
  add_test(NAME install_package
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install_package)
endif()
# The build with the optional parts off (-DRLC_WITH_POSTGRESQL=OFF -DRLC_BUILD_BENCHMARKS=OFF):
# configured afresh, its store suite built and run. Checked from the default build only.
if(RLC_WITH_POSTGRESQL AND RLC_BUILD_BENCHMARKS AND NOT RLC_SANITIZE AND NOT RLC_FUZZ)
  add_test(NAME build_options
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build_options/check.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/build_options)
endif()
rlc_add_test(analysis_test LIBS rlc_solver)
rlc_add_test(survival_test LIBS rlc_solver)

# The fuzz targets' checks (tests/fuzz/fuzz_targets.cc) on every input that once was a finding
# (tests/fuzz/regressions/<target>/), in the normal build and under the sanitizers.
if(NOT TARGET rlc_fuzz_targets)  # tests/fuzz/CMakeLists.txt defines it too
  add_library(rlc_fuzz_targets STATIC fuzz/fuzz_targets.cc)
  target_link_libraries(rlc_fuzz_targets PUBLIC rlc_api rlc_store rlc_solver PRIVATE rlc_warnings)
  target_compile_definitions(rlc_fuzz_targets PRIVATE RLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
rlc_add_test(fuzz_regression_test LIBS rlc_fuzz_targets)

# The README's curl walk-through, run as written against the real server (small examples).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME readme_walkthrough_test
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/readme_walkthrough_test.py --binary $<TARGET_FILE:rlc>)
# scripts/check-deploy.py catches what it exists to catch (a missing .dockerignore, ...).
add_test(NAME check_deploy_test COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_deploy_test.py)
