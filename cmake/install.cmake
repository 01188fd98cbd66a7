# `cmake --install build/release [--prefix DIR]`: the rlc binary, the libraries (rlc::common,
# rlc::models, rlc::solver), their headers under include/rlc/, a CMake package (find_package(rlc))
# and a pkg-config file (rlc.pc). tests/install/ builds a small outside project against it.

include(CMakePackageConfigHelpers)

set_target_properties(rlc_common PROPERTIES EXPORT_NAME common)
set_target_properties(rlc_models PROPERTIES EXPORT_NAME models)
set_target_properties(rlc_solver PROPERTIES EXPORT_NAME solver)
install(TARGETS rlc_common rlc_models rlc_solver EXPORT rlcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS rlc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir common models solver)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rlc/${dir}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/generated/common/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rlc/common)

set(rlc_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/rlc)
install(EXPORT rlcTargets NAMESPACE rlc:: DESTINATION ${rlc_cmake_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/rlcConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/rlcConfig.cmake INSTALL_DESTINATION ${rlc_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rlcConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rlcConfig.cmake ${PROJECT_BINARY_DIR}/rlcConfigVersion.cmake
        DESTINATION ${rlc_cmake_dir})

# The .pc file finds its prefix from where it lies, so that `cmake --install --prefix DIR` works.
file(RELATIVE_PATH rlc_pc_to_prefix "/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/")
configure_file(${PROJECT_SOURCE_DIR}/cmake/rlc.pc.in ${PROJECT_BINARY_DIR}/rlc.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/rlc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
