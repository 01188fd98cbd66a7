#!/usr/bin/env bash
# The main job: installs what is missing, builds, and starts the service at
# http://127.0.0.1:8080 (API under /api/v1, the viewer at /) with its SQLite database in ./data/.
# Flags pass through to `rlc serve` (e.g. --port 9090 --workers 4); so do RLC_* variables.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh release
mkdir -p data
exec build/release/server/rlc serve --static static "$@"
