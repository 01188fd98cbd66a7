add_library(rlc_cli STATIC cli.cc)
target_include_directories(rlc_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_cli PUBLIC rlc_solver PRIVATE rlc_warnings)

add_executable(rlc main.cc)
target_link_libraries(rlc PRIVATE rlc_cli rlc_warnings)

add_subdirectory(store)
