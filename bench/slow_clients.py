#!/usr/bin/env python3
"""/healthz latency while slow clients hold connections open (docs/RELIABILITY.md, "Slow clients").

Starts `rlc serve` on a temporary database (or uses --port of a running one), opens --slow
connections that each send a request line and then one header line every --interval seconds (a
"slowloris"), and meanwhile probes /healthz on fresh connections every --probe-every seconds, each
with a --timeout. Reports the probes' latency (median, 95th percentile, max) and failures, and how
the slow connections ended (answered 408 at the server's request deadline, closed, or still open).
Loopback only; bounded by --seconds.

    python3 bench/slow_clients.py --slow 64 --seconds 20
    python3 bench/slow_clients.py --binary /path/to/other/rlc --slow 64 --seconds 20   # another build
"""

import argparse
import pathlib
import shutil
import signal
import socket
import statistics
import subprocess
import tempfile
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def probe(port, timeout):
    """One GET /healthz on a fresh connection: its latency in seconds, or None on failure."""
    start = time.monotonic()
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
            s.settimeout(max(0.01, timeout - (time.monotonic() - start)))
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            answer = b""
            while b"\r\n\r\n" not in answer:
                chunk = s.recv(4096)
                if not chunk:
                    break
                answer += chunk
            if not answer.startswith(b"HTTP/1.1 200"):
                return None
    except OSError:
        return None
    return time.monotonic() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--binary", default=str(ROOT / "build" / "release" / "server" / "rlc"))
    parser.add_argument("--port", type=int, help="probe a running server instead of starting one")
    parser.add_argument("--slow", type=int, default=64, help="slow connections")
    parser.add_argument("--interval", type=float, default=1.0, help="seconds between a slow client's header lines")
    parser.add_argument("--seconds", type=float, default=20.0, help="how long to probe")
    parser.add_argument("--probe-every", type=float, default=0.1)
    parser.add_argument("--timeout", type=float, default=2.0, help="a probe's timeout")
    args = parser.parse_args()

    server = None
    workdir = None
    port = args.port
    if port is None:
        workdir = tempfile.mkdtemp(prefix="rlc-slow-clients-")
        port = free_port()
        server = subprocess.Popen([args.binary, "serve", "--port", str(port), "--store", workdir + "/rlc.db",
                                   "--workers", "1", "--static", str(ROOT / "static")],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        for _ in range(100):
            if probe(port, 1.0) is not None:
                break
            time.sleep(0.1)
    try:
        slow, opened_at = [], time.monotonic()
        for _ in range(args.slow):
            s = socket.create_connection(("127.0.0.1", port), timeout=10)
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            slow.append(s)
        connect_seconds = time.monotonic() - opened_at
        ended = {}  # index -> (seconds after opening, how)
        lock = threading.Lock()
        stop = threading.Event()

        def trickle():
            line = 0
            while not stop.is_set():
                for i, s in enumerate(slow):
                    if i in ended:
                        continue
                    try:
                        s.sendall(b"X-Slow-%d: 1\r\n" % line)
                    except OSError:
                        with lock:
                            ended.setdefault(i, (time.monotonic() - opened_at, "closed"))
                line += 1
                stop.wait(args.interval)

        def watch(i, s):
            s.settimeout(args.seconds + 15)
            try:
                answer = s.recv(4096)
                how = "408" if answer.startswith(b"HTTP/1.1 408") else ("closed" if not answer else answer[:12].decode())
            except OSError:
                how = "open"
            with lock:
                ended.setdefault(i, (time.monotonic() - opened_at, how))

        threads = [threading.Thread(target=trickle, daemon=True)]
        threads += [threading.Thread(target=watch, args=(i, s), daemon=True) for i, s in enumerate(slow)]
        for t in threads:
            t.start()
        latencies, failures = [], 0
        start = time.monotonic()
        while time.monotonic() - start < args.seconds:
            latency = probe(port, args.timeout)
            if latency is None:
                failures += 1
            else:
                latencies.append(latency)
            time.sleep(args.probe_every)
        stop.set()
        with lock:
            still_open = args.slow - len(ended)
            kinds = {}
            for at, how in ended.values():
                kinds.setdefault(how, []).append(at)
        for s in slow:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            s.close()
        print(f"{args.slow} slow connections (a header line every {args.interval} s), opened in {connect_seconds:.2f} s")
        total = len(latencies) + failures
        if latencies:
            latencies.sort()
            p95 = latencies[min(len(latencies) - 1, int(0.95 * len(latencies)))]
            print(f"/healthz probes: {total}, failed (no 200 within {args.timeout} s): {failures}; latency median "
                  f"{statistics.median(latencies) * 1000:.1f} ms, p95 {p95 * 1000:.1f} ms, max {latencies[-1] * 1000:.1f} ms")
        else:
            print(f"/healthz probes: {total}, all failed (no 200 within {args.timeout} s)")
        for how, ats in sorted(kinds.items()):
            print(f"slow connections ended '{how}': {len(ats)}, after {min(ats):.1f}-{max(ats):.1f} s")
        print(f"slow connections still open after {args.seconds:.0f} s of probes: {still_open}")
    finally:
        if server is not None:
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(30)
            except subprocess.TimeoutExpired:
                server.kill()
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    main()
