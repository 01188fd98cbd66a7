#!/usr/bin/env bash
# The optional parts really are optional: a build configured with -DRLC_WITH_POSTGRESQL=OFF and
# -DRLC_BUILD_BENCHMARKS=OFF never asks for libpq or Google Benchmark (CMake is told to fail any
# search for them), has no PostgreSQL store or benchmark target, and its store suite passes on
# SQLite alone, refusing a PostgreSQL location with the option named. The default build (the one
# ctest runs from) has both parts. Only the store is compiled here, to keep the check cheap.
#   tests/build_options/check.sh SOURCE_DIR DEFAULT_BUILD_DIR WORK_DIR   (ctest: build_options)
set -euo pipefail
source_dir="$1" default_build="$2" work="$3"
fail() { echo "build_options: $*" >&2; exit 1; }

grep -qx 'RLC_WITH_POSTGRESQL:BOOL=ON' "$default_build/CMakeCache.txt" || fail "the default build is not built with PostgreSQL"
grep -qx 'RLC_BUILD_BENCHMARKS:BOOL=ON' "$default_build/CMakeCache.txt" || fail "the default build has no benchmarks"

rm -rf "$work"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
cmake -S "$source_dir" -B "$work" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DRLC_WITH_POSTGRESQL=OFF -DRLC_BUILD_BENCHMARKS=OFF -DRLC_BUILD_PYTHON=OFF \
  -DCMAKE_DISABLE_FIND_PACKAGE_PostgreSQL=ON -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON \
  >"$work.configure.log" 2>&1 || { cat "$work.configure.log" >&2; fail "configure without PostgreSQL and benchmarks failed"; }

targets="$(cmake --build "$work" --target help)"
for t in rlc_bench rlc_store_bench service_test postgres_job_store; do
  if grep -q "$t" <<<"$targets"; then fail "target $t exists without PostgreSQL/benchmarks"; fi
done
grep -q 'store_test' <<<"$targets" || fail "no store suite in the build without PostgreSQL"

cmake --build "$work" --target store_test --parallel 2 >"$work.build.log" 2>&1 ||
  { tail -40 "$work.build.log" >&2; fail "the store suite does not build without PostgreSQL"; }
if nm -C "$work/server/store/store_test" | grep -q ' U PQ'; then fail "the store suite links libpq"; fi
listed="$("$work/server/store/store_test" --gtest_list_tests)"
if grep -q postgres <<<"$listed"; then fail "PostgreSQL cases in a build without it"; fi
grep -q APostgresLocationNamesTheBuildOption <<<"$listed" || fail "the refusal test is missing"
"$work/server/store/store_test" --gtest_brief=1 || fail "the store suite fails without PostgreSQL"
echo "build_options: built and passed without PostgreSQL and Google Benchmark"
