# libFuzzer targets, one per input path (scripts/fuzz.sh builds them into build/fuzz and runs
# each on its seed corpus in corpus/<target>/). Configured only with -DRLC_FUZZ=ON and clang; the
# libraries they link are the normal ones, instrumented by the top-level RLC_FUZZ flags. The
# checks themselves (fuzz_targets.cc) are also built into the normal suite's
# fuzz_regression_test, which replays regressions/.

if(NOT TARGET rlc_fuzz_targets)  # tests/CMakeLists.txt defines it too
  add_library(rlc_fuzz_targets STATIC fuzz_targets.cc)
  target_link_libraries(rlc_fuzz_targets PUBLIC rlc_api rlc_store rlc_solver PRIVATE rlc_warnings)
  target_compile_definitions(rlc_fuzz_targets PRIVATE RLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

foreach(name fuzz_problem fuzz_result fuzz_api)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE rlc_fuzz_targets rlc_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
