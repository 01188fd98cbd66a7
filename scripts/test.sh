#!/usr/bin/env bash
# The test command: installs what is missing, builds, and runs every test.
#   scripts/test.sh              release build, all tests, a short soak under faults
#   scripts/test.sh --sanitize   also the whole suite under AddressSanitizer + UBSan (clang) and
#                                a short fuzz run of every libFuzzer target of that build
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=0
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    *) echo "test.sh: unknown option $arg" >&2; exit 2 ;;
  esac
done

# Each stage's start and the time so far go to stderr, so that a slow run shows where its time went.
stage() { echo "test.sh: [$(date -u +%H:%M:%S), ${SECONDS} s in] $*" >&2; }
stage "install-deps"
scripts/install-deps.sh
python3 scripts/check-deploy.py
stage "release build"
scripts/build.sh release
# A throwaway PostgreSQL server on loopback for the PostgreSQL store's tests, stopped on exit.
# (RLC_TEST_POSTGRES_URL already set: that server is used instead.)
if [ -z "${RLC_TEST_POSTGRES_URL:-}" ]; then
  postgres_out="$(scripts/start-test-postgres.sh start)"
  export RLC_TEST_POSTGRES_URL="$(sed -n 1p <<<"$postgres_out")"
  postgres_dir="$(sed -n 2p <<<"$postgres_out")"
  trap 'scripts/start-test-postgres.sh stop "$postgres_dir"' EXIT
  echo "test.sh: PostgreSQL for the tests at $RLC_TEST_POSTGRES_URL" >&2
fi
stage "release suite"
ctest --test-dir build/release --output-on-failure --timeout 900 --parallel "$(nproc)"
# The viewer in headless Chromium against the real server.
stage "browser"
scripts/test-browser.sh
# The service under faults: workers, job processes and the server SIGKILLed while jobs run;
# nothing may be lost or duplicated.
stage "soak"
python3 scripts/soak.py --duration 60 --jobs 150 --drain 180

if [ "$sanitize" -eq 1 ]; then
  stage "sanitizer build"
  scripts/build.sh sanitize
  stage "sanitizer suite"
  # Slow integration tests are labelled "slow" and skipped under the sanitizers.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build/sanitize --output-on-failure --timeout 1800 --label-exclude slow --parallel "$(nproc)"
  # Each fuzz target of the same build for 10 s on its seed corpus (fails on any finding).
  stage "fuzz"
  RLC_FUZZ_BUILD=build/sanitize scripts/fuzz.sh 10
fi
stage "done"
