add_library(rlc_common STATIC input_error.cc json_reader.cc)
target_include_directories(rlc_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_common PUBLIC nlohmann_json::nlohmann_json PRIVATE rlc_warnings)

# The version and source commit (common/version.h), regenerated at every build but rewritten only
# when they change.
set(RLC_VERSION_CC ${CMAKE_CURRENT_BINARY_DIR}/generated/rlc_version.cc)
add_custom_target(rlc_version_source
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${RLC_VERSION_CC}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/rlc_version.cmake
  BYPRODUCTS ${RLC_VERSION_CC}
  COMMENT "rlc version and source commit")
add_library(rlc_version STATIC ${RLC_VERSION_CC})
add_dependencies(rlc_version rlc_version_source)
target_include_directories(rlc_version PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rlc_version PUBLIC nlohmann_json::nlohmann_json)
