add_subdirectory(store)

pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(CLI11 2.1 REQUIRED)  # the command line's parser (header-only)

# The HTTP layer without sockets (handlers, phase data), testable in-process.
add_library(rlc_api STATIC api.cc access_policy.cc openapi.cc phase_data.cc problem_details.cc store_health.cc sweep.cc)
target_include_directories(rlc_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_api PUBLIC rlc_solver rlc_store PRIVATE rlc_warnings)

add_library(rlc_cli STATIC cli.cc http_server.cc worker.cc serve.cc)
target_include_directories(rlc_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_cli PUBLIC rlc_solver rlc_api rlc_store PkgConfig::HTTPLIB
  PRIVATE CLI11::CLI11 rlc_warnings)

add_executable(rlc main.cc)
target_link_libraries(rlc PRIVATE rlc_cli rlc_warnings)
