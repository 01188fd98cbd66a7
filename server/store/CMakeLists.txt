# The job store of the HTTP service (DESIGN.md section 4): the JobStore interface, its SQLite and
# PostgreSQL (libpq) implementations, and the one GoogleTest suite both run.

find_package(SQLite3 REQUIRED)

add_library(rlc_store STATIC job_store.cc sql_database.cc sql_job_store.cc sqlite_job_store.cc open_job_store.cc)
target_include_directories(rlc_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_store
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE SQLite::SQLite3 rlc_warnings)
if(RLC_WITH_POSTGRESQL)
  find_package(PostgreSQL REQUIRED)
  target_sources(rlc_store PRIVATE postgres_job_store.cc)
  target_link_libraries(rlc_store PRIVATE PostgreSQL::PostgreSQL)
  target_compile_definitions(rlc_store PRIVATE RLC_WITH_POSTGRESQL=1)
endif()

# The suite runs on both stores; built without PostgreSQL it runs on SQLite alone and checks that a
# PostgreSQL location is refused with the option named.
if(RLC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(store_test store_test.cc)
  # The tests also open the database directly (a hand-made version-1 file, integrity checks);
  # the PostgreSQL instance runs when RLC_TEST_POSTGRES_URL names a server.
  target_link_libraries(store_test PRIVATE rlc_store SQLite::SQLite3 Threads::Threads
    GTest::gtest GTest::gtest_main rlc_warnings)
  if(RLC_WITH_POSTGRESQL)
    target_link_libraries(store_test PRIVATE PostgreSQL::PostgreSQL)
    target_compile_definitions(store_test PRIVATE RLC_WITH_POSTGRESQL=1)
  endif()
  gtest_discover_tests(store_test
    TEST_PREFIX "store."  # so that `ctest -R store` selects the suite
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60)
endif()
