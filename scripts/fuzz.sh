#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) into build/fuzz and runs each on its seed
# corpus for the given time; fails on any crash, sanitizer report or leak.
#   scripts/fuzz.sh [seconds-per-target] [target...]   (default: 60 s; every target)
#   RLC_FUZZ_BUILD=build/sanitize scripts/fuzz.sh ...  the targets of that build instead (test.sh
#                                                      --sanitize: scripts/build.sh sanitize has them)
# New inputs found while fuzzing go to <build>/corpus/<target>/ (the seed corpus in
# tests/fuzz/corpus/ is read only); crashing inputs to <build>/crashes/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(fuzz_problem fuzz_result fuzz_api); fi
case "$seconds" in ''|*[!0-9]*) echo "fuzz.sh: seconds must be a whole number (got '$seconds')" >&2; exit 2 ;; esac

generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
build="${RLC_FUZZ_BUILD:-build/fuzz}"
if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DRLC_FUZZ=ON -DRLC_BUILD_TESTS=OFF -DRLC_BUILD_BENCHMARKS=OFF
fi
# Only the fuzz targets and the libraries they link, not the server or the tests.
cmake --build "$build" --parallel "$(nproc)" --target "${targets[@]}"

status=0
for target in "${targets[@]}"; do
  name="${target#fuzz_}"
  work="$build/corpus/$target"
  crashes="$build/crashes/$target"
  mkdir -p "$work" "$crashes"
  log="$build/$target.log"
  echo "fuzz.sh: $target for $seconds s (log $log)" >&2
  # The first corpus directory receives new inputs; the seeds stay as they are.
  if ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      "$build/tests/fuzz/$target" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 \
      -max_len=262144 -print_final_stats=1 -artifact_prefix="$crashes/" \
      "$work" "tests/fuzz/corpus/$name" >"$log" 2>&1; then
    # The last status line: executions, coverage (cov: edges, ft: features) and corpus size.
    grep -E '^#[0-9]+' "$log" | tail -n 1 >&2 || true
    grep -E '^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)' "$log" >&2 || true
  else
    echo "fuzz.sh: $target FAILED; the crashing input is in $crashes/:" >&2
    tail -n 60 "$log" >&2
    status=1
  fi
done
exit "$status"
