#!/usr/bin/env bash
# The README's set-up on a fresh Debian 12 machine: a minimal bookworm root (debootstrap
# --variant=minbase) gets a clean clone of this repository's HEAD (committed work only), then runs
# `scripts/run.sh` inside a chroot as a new user would (it installs every package, builds and
# serves), and checks `rlc passive examples/compass_gait_passive.json` and the service's /healthz.
# Prints a report with the time of each stage; exits 0 when every check passed. Everything it made
# (the root, its mounts, the processes in it) is removed on every exit path.
#
#   scripts/check-fresh-machine.sh [--test] [--keep] [--no-cache]
#     --test      also run `scripts/test.sh` inside (every test; about as long as CI)
#     --keep      leave the root in place (its path is printed), for looking around; mounts are undone
#     --no-cache  download every package; by default the host's /var/cache/apt/archives lends the
#                 .deb files it has (apt inside still chooses and installs every package itself)
#
# Run it (as root; it needs network access to the Debian mirror and ~4 GB in /var/tmp) before
# resolving anything that touches dependencies, the build or the Dockerfile. Its last run is in
# docs/FRESH_MACHINE.md.
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$PWD"
run_tests=0
keep=0
cache=1
for arg in "$@"; do
  case "$arg" in
    --test) run_tests=1 ;;
    --keep) keep=1 ;;
    --no-cache) cache=0 ;;
    *) echo "check-fresh-machine: unknown option $arg (--test, --keep, --no-cache)" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" -eq 0 ] || { echo "check-fresh-machine: run as root (debootstrap and chroot)" >&2; exit 2; }
command -v git >/dev/null || { echo "check-fresh-machine: needs git (to clone HEAD)" >&2; exit 2; }
scripts/install-deps.sh fresh
mirror="${RLC_DEBIAN_MIRROR:-http://deb.debian.org/debian}"

work="$(mktemp -d /var/tmp/rlc-fresh.XXXXXX)"
root="$work/root"
mkdir "$root"
server_pid=""
step_pid=""
started="$(date +%s)"
stage_start="$started"
report=()

# Ends the step under way and every process whose root directory is the fresh root (the server and
# what it started), then undoes the mounts innermost first, then removes the root (never crossing
# into a mount).
cleanup() {
  local status=$?
  trap - EXIT INT TERM
  for pid in $step_pid $server_pid; do kill -TERM -- "-$pid" 2>/dev/null || true; done
  for attempt in 1 2 3 4 5 6 7 8 9 10; do
    local pids=()
    for link in /proc/[0-9]*/root; do
      [ "$(readlink "$link" 2>/dev/null)" = "$root" ] && pids+=("$(basename "$(dirname "$link")")")
    done
    [ ${#pids[@]} -eq 0 ] && break
    if [ "$attempt" -lt 6 ]; then kill -TERM "${pids[@]}" 2>/dev/null || true; else kill -KILL "${pids[@]}" 2>/dev/null || true; fi
    sleep 1
  done
  for m in var/cache/apt/archives dev/pts dev sys proc; do
    if mountpoint -q "$root/$m"; then umount "$root/$m" || umount -l "$root/$m"; fi
  done
  if [ "$keep" -eq 1 ]; then
    echo "check-fresh-machine: the root is kept at $root" >&2
  elif ! grep -q " $root/" /proc/mounts; then
    rm -rf --one-file-system "$work"
  else
    echo "check-fresh-machine: $root still has mounts; not removed" >&2
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

stage() {  # stage NAME: records the time since the previous stage
  local now
  now="$(date +%s)"
  report+=("$(printf '%-44s %5d s' "$1" $((now - stage_start)))")
  echo "check-fresh-machine: $1 done after $((now - stage_start)) s" >&2
  stage_start="$now"
}
# A long step in a process group of its own, waited for so that a signal ends it at once.
step() {
  setsid "$@" &
  step_pid=$!
  local status=0
  wait "$step_pid" || status=$?
  step_pid=""
  return "$status"
}
in_root() { chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
  LANG=C.UTF-8 /bin/bash -c "$1"; }

echo "check-fresh-machine: debootstrap --variant=minbase bookworm into $root ($mirror)" >&2
cache_args=()
if [ "$cache" -eq 1 ] && [ -d /var/cache/apt/archives ]; then cache_args=(--cache-dir=/var/cache/apt/archives); fi
step debootstrap --variant=minbase "${cache_args[@]}" bookworm "$root" "$mirror" > "$work/debootstrap.log" 2>&1 \
  || { tail -20 "$work/debootstrap.log" >&2; exit 1; }
stage "debootstrap --variant=minbase bookworm"

# What any machine has that a chroot does not: name resolution, the kernel's file systems; and no
# service may start inside the root (PostgreSQL's package would start a cluster).
cp /etc/resolv.conf "$root/etc/resolv.conf"
cat > "$root/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb ${mirror%/debian}/debian-security bookworm-security main
EOF
mount -t proc proc "$root/proc"
mount -t sysfs sys "$root/sys"
mount --bind /dev "$root/dev"
mount --bind /dev/pts "$root/dev/pts"
if [ "$cache" -eq 1 ] && [ -d /var/cache/apt/archives ]; then
  mount --bind /var/cache/apt/archives "$root/var/cache/apt/archives"
fi
printf '#!/bin/sh\nexit 101\n' > "$root/usr/sbin/policy-rc.d"
chmod +x "$root/usr/sbin/policy-rc.d"

commit="$(git rev-parse HEAD)"
git clone --quiet --no-hardlinks "$repo" "$root/root/rlc"
git -C "$root/root/rlc" checkout --quiet "$commit"
stage "clean clone of HEAD ($(git rev-parse --short HEAD))"

port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
log="$root/root/run.log"
# The README's first command, as a new user types it (plus a free port).
setsid chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
  LANG=C.UTF-8 /bin/bash -c "cd /root/rlc && exec scripts/run.sh --port $port" > "$log" 2>&1 &
server_pid=$!
healthz=""
for _ in $(seq 1 7200); do  # up to 2 h for the packages and the build
  if ! kill -0 "$server_pid" 2>/dev/null; then
    echo "check-fresh-machine: scripts/run.sh exited; its last lines:" >&2
    tail -40 "$log" >&2
    exit 1
  fi
  if healthz="$(curl -fsS "http://127.0.0.1:$port/healthz" 2>/dev/null)"; then break; fi
  sleep 1
done
[ -n "$healthz" ] || { echo "check-fresh-machine: no /healthz after 2 h" >&2; tail -40 "$log" >&2; exit 1; }
stage "scripts/run.sh: packages, build, serving"
named="$(grep -m1 '^install-deps: installing' "$log" | wc -w)"
installed="$(grep -m1 -o '[0-9]* newly installed' "$log" | cut -d' ' -f1)"

passive="$(in_root 'cd /root/rlc && build/release/server/rlc passive examples/compass_gait_passive.json')"
period="$(python3 -c 'import json, sys; g = json.loads(sys.argv[1]); assert g["stable"]; print(round(g["period"], 4))' "$passive")"
stage "rlc passive examples/compass_gait_passive.json"

if [ "$run_tests" -eq 1 ]; then
  kill -TERM -- "-$server_pid" 2>/dev/null || true
  wait "$server_pid" 2>/dev/null || true
  server_pid=""
  step chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    LANG=C.UTF-8 /bin/bash -c 'cd /root/rlc && scripts/test.sh' > "$root/root/test.log" 2>&1 \
    || { echo "check-fresh-machine: scripts/test.sh failed; its last lines:" >&2; tail -40 "$root/root/test.log" >&2; exit 1; }
  stage "scripts/test.sh"
fi

echo
echo "check-fresh-machine: passed on a fresh Debian 12 (bookworm, minbase) root, commit $commit"
printf '  %s\n' "${report[@]}"
echo "  total                                        $(( $(date +%s) - started )) s"
echo "  scripts/install-deps.sh: $((named - 2)) packages named, $installed installed with their dependencies"
echo "  /healthz: $healthz"
echo "  rlc passive: stable, period $period s"
