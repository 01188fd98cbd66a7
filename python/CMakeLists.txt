# The Python package rlc in build/<flavour>/python/rlc: the modules of python/rlc/ copied beside
# the compiled binding rlc/_core (pybind11), so that PYTHONPATH=build/release/python finds it.

# Debian's interpreter, the one python3-numpy and the others are installed for (another python3,
# say a pyenv shim, may come first on PATH). -DPython_EXECUTABLE=... picks another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)
find_path(PYBIND11_JSON_INCLUDE_DIR pybind11_json/pybind11_json.hpp REQUIRED)

set(rlc_python_dir ${PROJECT_BINARY_DIR}/python/rlc)
# NO_EXTRAS: no link-time optimisation (the module links the static libraries; LTO would only
# lengthen the build).
pybind11_add_module(rlc_python MODULE NO_EXTRAS rlc/_core.cc)
set_target_properties(rlc_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${rlc_python_dir})
target_include_directories(rlc_python SYSTEM PRIVATE ${PYBIND11_JSON_INCLUDE_DIR})
target_link_libraries(rlc_python PRIVATE rlc_solver rlc_warnings)

set(rlc_python_sources __init__.py errors.py client.py tape.py progress.py)
set(rlc_python_outputs)
foreach(file ${rlc_python_sources})
  add_custom_command(OUTPUT ${rlc_python_dir}/${file}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/rlc/${file} ${rlc_python_dir}/${file}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rlc/${file})
  list(APPEND rlc_python_outputs ${rlc_python_dir}/${file})
endforeach()
add_custom_target(rlc_python_files ALL DEPENDS ${rlc_python_outputs})
add_dependencies(rlc_python rlc_python_files)

# pytest over python/tests, one ctest test per file so that they run in parallel.
if(RLC_BUILD_TESTS)
  file(GLOB rlc_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test ${rlc_python_tests})
    get_filename_component(name ${test} NAME_WE)
    add_test(NAME python.${name} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test})
    set_tests_properties(python.${name} PROPERTIES ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;RLC_BINARY=$<TARGET_FILE:rlc>;RLC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
