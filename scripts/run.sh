#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the rough-terrain walking demo (the
# passive compass gait cycle, tracked by periodic LQR, on slopes drawn from [2, 8] degrees).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh release
exec build/release/server/rlc simulate examples/compass_gait_rough.json --walkers 20 --steps 100 --seed 1 "$@"
