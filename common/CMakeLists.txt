include(${PROJECT_SOURCE_DIR}/cmake/source_commit.cmake)  # RLC_SOURCE_COMMIT
configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/common/version.h @ONLY)

add_library(rlc_common STATIC input_error.cc json_reader.cc npz.cc)
# In the build the sources' root (and the generated headers); installed, headers are under
# include/rlc/ (cmake/install.cmake), which stays on the path so that their own includes resolve.
target_include_directories(rlc_common PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/rlc> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(rlc_common PUBLIC cxx_std_20)
target_link_libraries(rlc_common PUBLIC nlohmann_json::nlohmann_json PRIVATE $<BUILD_INTERFACE:rlc_warnings>)
