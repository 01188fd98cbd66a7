#!/usr/bin/env bash
# The installed package, as another project uses it: `cmake --install` into a fresh prefix, then a
# small outside project (consumer/) built against it twice, with find_package(rlc) and with
# pkg-config, must print what the installed `rlc passive` prints and name a bad field's pointer.
#   tests/install/check.sh BUILD_DIR WORK_DIR      (ctest runs it as install_package)
set -euo pipefail
build="$1" work="$2"
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$work"
mkdir -p "$work"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" >"$work/install.log"

for f in include/rlc/solver/run.h include/rlc/common/version.h include/rlc/models/registry.h bin/rlc; do
  [ -e "$prefix/$f" ] || { echo "check.sh: $f not installed" >&2; exit 1; }
done
libdir="$(dirname "$(find "$prefix" -name librlc_solver.a | head -1)")"
[ -f "$libdir/librlc_models.a" ] && [ -f "$libdir/librlc_common.a" ] || { echo "check.sh: libraries missing" >&2; exit 1; }
[ -f "$libdir/pkgconfig/rlc.pc" ] || { echo "check.sh: rlc.pc not installed" >&2; exit 1; }
[ -f "$libdir/cmake/rlc/rlcConfig.cmake" ] || { echo "check.sh: the CMake package is not installed" >&2; exit 1; }

problem="$here/../../examples/compass_gait_passive.json"
"$prefix/bin/rlc" passive "$problem" >"$work/expected.json"

# find_package(rlc): rlc::solver brings its headers, its libraries and theirs (Ipopt, Eigen, ...).
cmake -S "$here/consumer" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Debug >"$work/configure.log"
cmake --build "$work/cmake" >"$work/build.log"
"$work/cmake/rlc_consumer" "$problem" >"$work/cmake.json" 2>"$work/cmake.err"
diff "$work/expected.json" "$work/cmake.json"
grep -qx "rlc [0-9.]*: /terrain/distribution/low" "$work/cmake.err"

# pkg-config --cflags --libs rlc
flags="$(PKG_CONFIG_PATH="$libdir/pkgconfig" pkg-config --cflags --libs rlc)"
# shellcheck disable=SC2086  # the flags are words
c++ "$here/consumer/main.cc" -o "$work/pkgconfig_consumer" $flags
"$work/pkgconfig_consumer" "$problem" >"$work/pkgconfig.json" 2>"$work/pkgconfig.err"
diff "$work/expected.json" "$work/pkgconfig.json"
grep -qx "rlc [0-9.]*: /terrain/distribution/low" "$work/pkgconfig.err"
echo "check.sh: the installed rlc builds an outside project with find_package and with pkg-config"
