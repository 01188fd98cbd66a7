#!/usr/bin/env bash
# Installs every Debian 12 package rlc needs to build, test and serve.
# Idempotent: packages already present are skipped, so a warm machine spends no time here.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build
  # Ipopt and what its pkg-config flags link (-ldmumps_seq -llapack -lblas -lgfortran): only the
  # -dev packages ship the unversioned libraries the linker looks for.
  coinor-libipopt-dev libmumps-seq-dev liblapack-dev libblas-dev libgfortran-12-dev libeigen3-dev
  libcpp-httplib-dev nlohmann-json3-dev libsqlite3-dev sqlite3
  libpq-dev postgresql  # the PostgreSQL store, and a throwaway server for its tests
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-yaml curl
  # The Python package (python/): the in-process binding, its tests and the examples' plots;
  # openapi-specification ships the OpenAPI 3.0 JSON Schema the API document is validated against.
  python3-dev pybind11-dev pybind11-json-dev python3-numpy python3-pytest python3-matplotlib
  python3-jsonschema openapi-specification
  chromium  # the viewer's end-to-end test (driven by playwright-core from npm)
  clang-14 libclang-rt-14-dev  # the libFuzzer targets (scripts/fuzz.sh)
)
# Node.js for that test: Debian's nodejs and npm unless a node is already installed (another
# distribution's nodejs package, e.g. NodeSource's, bundles npm and conflicts with Debian's).
if ! command -v node >/dev/null 2>&1; then packages+=(nodejs npm); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present" >&2
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
