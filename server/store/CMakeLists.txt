# The job store of the HTTP service (DESIGN.md section 4): the JobStore interface and its SQLite
# implementation, with its GoogleTest suite.

find_package(SQLite3 REQUIRED)

add_library(rlc_store STATIC job_store.cc sqlite_job_store.cc)
target_include_directories(rlc_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_store
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE SQLite::SQLite3 rlc_warnings)

if(RLC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(store_test store_test.cc)
  # The tests also open the database directly (a hand-made version-1 file, integrity checks).
  target_link_libraries(store_test PRIVATE rlc_store SQLite::SQLite3 Threads::Threads
    GTest::gtest GTest::gtest_main rlc_warnings)
  gtest_discover_tests(store_test
    TEST_PREFIX "store."  # so that `ctest -R store` selects the suite
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60)
endif()
