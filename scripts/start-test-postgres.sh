#!/usr/bin/env bash
# A throwaway PostgreSQL cluster for the tests: initdb in a fresh temporary directory, listening
# on 127.0.0.1 only, on a free port, trusting local connections (nothing but this machine can
# reach it). PostgreSQL refuses to run as root, so as root the cluster belongs to the `postgres`
# user (made by Debian's postgresql package) and runs under runuser.
#   scripts/start-test-postgres.sh start   prints: the URL, then the directory (for stop)
#   scripts/start-test-postgres.sh stop DIR
set -euo pipefail

bin=""
for candidate in /usr/lib/postgresql/*/bin; do
  if [ -x "$candidate/initdb" ]; then bin="$candidate"; fi  # the newest installed
done
if [ -z "$bin" ]; then
  echo "start-test-postgres: no initdb under /usr/lib/postgresql/*/bin (install postgresql)" >&2
  exit 1
fi

as_owner() {
  if [ "$(id -u)" -eq 0 ]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

case "${1:-}" in
  start)
    dir="$(mktemp -d /tmp/rlc-test-postgres.XXXXXX)"
    if [ "$(id -u)" -eq 0 ]; then chown postgres "$dir"; fi
    # A free port from the OS (the cluster takes it a moment later; retried if taken meanwhile).
    for attempt in 1 2 3; do
      port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
      if [ ! -f "$dir/data/PG_VERSION" ]; then
        as_owner "$bin/initdb" -D "$dir/data" -U rlc -A trust -E UTF8 --locale=C >"$dir/initdb.log" 2>&1 || {
          cat "$dir/initdb.log" >&2
          exit 1
        }
      fi
      # Loopback only; the socket directory inside the temporary directory.
      if as_owner "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 30 \
           -o "-c listen_addresses=127.0.0.1 -p $port -k $dir -c fsync=off -c max_connections=200" \
           start >/dev/null; then
        as_owner "$bin/createdb" -h 127.0.0.1 -p "$port" -U rlc rlc_test
        # Loopback needs neither TLS nor GSSAPI (and skipping them keeps libpq from loading either).
        echo "postgres://rlc@127.0.0.1:$port/rlc_test?sslmode=disable&gssencmode=disable"
        echo "$dir"
        exit 0
      fi
    done
    cat "$dir/server.log" >&2
    exit 1
    ;;
  stop)
    dir="${2:?stop needs the directory start printed}"
    case "$dir" in
      /tmp/rlc-test-postgres.*) ;;
      *) echo "start-test-postgres: refusing to remove $dir" >&2; exit 2 ;;
    esac
    as_owner "$bin/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null 2>&1 || true
    rm -rf "$dir"
    ;;
  *)
    echo "usage: scripts/start-test-postgres.sh start | stop DIR" >&2
    exit 2
    ;;
esac
