#!/usr/bin/env bash
# Installs the Debian 12 packages rlc needs, by group:
#   scripts/install-deps.sh                 every group (what scripts/run.sh and scripts/test.sh use)
#   scripts/install-deps.sh build check     only these groups (the Dockerfile's build stage)
# Groups:
#   build    compile and link everything `scripts/build.sh` builds (rlc, the tests, the benchmarks)
#   check    what `ctest` runs besides the built programs (Python, curl)
#   postgres a throwaway PostgreSQL server for the PostgreSQL store's tests (scripts/test.sh)
#   browser  the viewer's end-to-end test (scripts/test-browser.sh): Chromium and Node.js
#   fuzz     the libFuzzer targets (scripts/fuzz.sh): clang
#   fresh    scripts/check-fresh-machine.sh: debootstrap (not in the default set)
# Idempotent: packages already present are skipped, so a warm machine spends no time here.
set -euo pipefail

# Each package is the Debian package that ships what the build looks for (audited against every
# find_package, pkg_check_modules and -l flag; README "Two commands").
group_build=(
  build-essential cmake pkg-config ninja-build
  git                            # records the source commit in every result (cmake/source_commit.cmake)
  # Ipopt and what its pkg-config flags link (-ldmumps_seq -llapack -lblas -lgfortran; -lquadmath
  # comes with gcc): only the -dev packages ship the unversioned libraries the linker looks for.
  coinor-libipopt-dev libmumps-seq-dev liblapack-dev libblas-dev libgfortran-12-dev
  # dmumps_c.h: rlc factorises the KKT matrix at a solution itself, with Ipopt's MUMPS
  # (solver/second_order.cc; linked through Ipopt's -ldmumps_seq)
  libmumps-headers-dev
  # The libblas.so.3 that Ipopt's MUMPS calls at run time (Debian's alternative; it outranks the
  # reference BLAS of libblas3): a faster factorisation, and the same BLAS on a fresh machine as on
  # the machines the results were measured on, since Ipopt's path on the hard problems turns on its
  # rounding (BENCHMARKS.md, "The paper's example in a second").
  libopenblas0-serial
  libeigen3-dev                  # find_package(Eigen3)
  liburdfdom-dev                 # robots described by a URDF document (models/urdf_robot.h)
  nlohmann-json3-dev             # find_package(nlohmann_json)
  libcpp-httplib-dev             # pkg_check_modules(cpp-httplib)
  libsqlite3-dev                 # find_package(SQLite3)
  libpq-dev                      # find_package(PostgreSQL): libpq
  libgtest-dev libgmock-dev      # find_package(GTest)
  libbenchmark-dev               # find_package(benchmark)
  liburdfdom-dev                 # pkg_check_modules(urdfdom): robots described by a URDF document
  libcli11-dev                   # find_package(CLI11): the command line
  python3                        # find_package(Python3): the README walk-through test
  # The Python package (python/): its pybind11 binding (find_package(Python ... Development.Module),
  # find_package(pybind11), pybind11_json's header).
  python3-dev pybind11-dev pybind11-json-dev
)
# ctest's Python suites (python/tests: numpy, pytest, matplotlib for the examples' plots, and the
# OpenAPI 3.0 JSON Schema the API document is validated against), check-deploy's YAML, curl for the
# README walk-through.
group_check=(python3-yaml curl sqlite3 python3-numpy python3-pytest python3-matplotlib python3-jsonschema
             openapi-specification)
group_postgres=(postgresql)
group_browser=(chromium)
group_fuzz=(clang-14 libclang-rt-14-dev)
group_fresh=(debootstrap)
# Node.js for the browser test: Debian's nodejs and npm unless a node is already installed
# (another distribution's nodejs package, e.g. NodeSource's, bundles npm and conflicts with Debian's).
if ! command -v node >/dev/null 2>&1; then group_browser+=(nodejs npm); fi

groups=("$@")
if [ ${#groups[@]} -eq 0 ]; then groups=(build check postgres browser fuzz); fi
packages=()
for g in "${groups[@]}"; do
  case "$g" in
    build) packages+=("${group_build[@]}") ;;
    check) packages+=("${group_check[@]}") ;;
    postgres) packages+=("${group_postgres[@]}") ;;
    browser) packages+=("${group_browser[@]}") ;;
    fuzz) packages+=("${group_fuzz[@]}") ;;
    fresh) packages+=("${group_fresh[@]}") ;;
    *) echo "install-deps: unknown group '$g' (build, check, postgres, browser, fuzz, fresh)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages of ${groups[*]} present" >&2
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
