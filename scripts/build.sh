#!/usr/bin/env bash
# Configures and builds one flavour of rlc into build/<flavour>.
#   scripts/build.sh [release|debug|sanitize]   (default: release)
set -euo pipefail
cd "$(dirname "$0")/.."
flavour="${1:-release}"
case "$flavour" in
  release)  args=(-DCMAKE_BUILD_TYPE=Release) ;;
  debug)    args=(-DCMAKE_BUILD_TYPE=Debug) ;;
  # ASan + UBSan under clang, with the libFuzzer targets (scripts/fuzz.sh runs them from this
  # build): one instrumented build for the suite and the fuzzing. Line tables only (-g1): the
  # reports still name file and line, without the full debug information of Eigen's templates.
  # -O2: at -O1 the numerical tests ran too slowly under ASan. No Python package under the
  # sanitizers: an ASan-built module loads only into an ASan process.
  sanitize) args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG"
                  -DCMAKE_CXX_COMPILER=clang++-14 -DRLC_FUZZ=ON -DRLC_BUILD_BENCHMARKS=OFF -DRLC_BUILD_PYTHON=OFF) ;;
  *) echo "build.sh: unknown flavour '$flavour' (release, debug, sanitize)" >&2; exit 2 ;;
esac
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [ ! -f "build/$flavour/CMakeCache.txt" ]; then
  cmake -S . -B "build/$flavour" "${generator[@]}" "${args[@]}"
fi
cmake --build "build/$flavour" --parallel "$(nproc)"
