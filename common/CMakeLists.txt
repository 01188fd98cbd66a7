add_library(rlc_common STATIC input_error.cc json_reader.cc)
target_include_directories(rlc_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_common PUBLIC nlohmann_json::nlohmann_json PRIVATE rlc_warnings)
