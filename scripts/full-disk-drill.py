#!/usr/bin/env python3
"""A full disk under a running `rlc serve`, and the space coming back (docs/RELIABILITY.md).

Needs root (it mounts a small tmpfs) and a built rlc. The database lives on the tmpfs; a solve runs
while a filler file takes every free byte; then the filler is deleted. Reports what /readyz and
submissions answer while the disk is full, how long after the space returns /readyz is 200 again
and a submission is accepted, and how every job ended (none may stay running).

    sudo python3 scripts/full-disk-drill.py [--binary build/release/server/rlc] [--size-mb 2]
"""

import argparse
import http.client
import json
import os
import pathlib
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Service:
    def __init__(self, port):
        self.port = port

    def request(self, method, path, body=None):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=10)
        try:
            headers = {"Content-Type": "application/json"} if body is not None else {}
            conn.request(method, path, body=json.dumps(body) if body is not None else None, headers=headers)
            r = conn.getresponse()
            text = r.read().decode("utf-8", "replace")
            try:
                return r.status, json.loads(text)
            except ValueError:
                return r.status, text
        except OSError as e:
            return 0, str(e)
        finally:
            conn.close()


def small_problem(iterations):
    problem = json.loads((ROOT / "examples" / "compass_gait_robust.json").read_text())
    problem["transcription"]["knots"] = 20
    problem["terrain"]["samples"]["count"] = 3
    problem["solver"]["max_iterations"] = iterations
    return problem


def fill(path):
    """Writes zeros to `path` until the file system is full; returns the bytes written."""
    written = 0
    block = b"\0" * 65536
    with open(path, "wb", buffering=0) as f:
        while True:
            try:
                written += f.write(block)
            except OSError:
                break
        # The last bytes, to the very end.
        for size in (4096, 512, 1):
            while True:
                try:
                    written += f.write(b"\0" * size)
                except OSError:
                    break
    return written


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--binary", default=str(ROOT / "build" / "release" / "server" / "rlc"))
    parser.add_argument("--size-mb", type=int, default=2)
    parser.add_argument("--full-seconds", type=float, default=10.0, help="how long the disk stays full")
    parser.add_argument("--end-seconds", type=float, default=300.0, help="how long to wait for every job to end")
    args = parser.parse_args()
    if os.geteuid() != 0:
        sys.exit("full-disk-drill: needs root (it mounts a tmpfs)")
    # A timeout's SIGTERM still unmounts and stops the server (the finally below).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
    mount = pathlib.Path(tempfile.mkdtemp(prefix="rlc-full-disk-"))
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={args.size_mb}m", "tmpfs", str(mount)], check=True)
    server = None
    try:
        port = free_port()
        log = open(mount.parent / (mount.name + ".log"), "w")
        server = subprocess.Popen([args.binary, "serve", "--port", str(port), "--store", str(mount / "rlc.db"),
                                   "--workers", "1", "--static", str(ROOT / "static")],
                                  stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        service = Service(port)
        for _ in range(100):
            if service.request("GET", "/healthz")[0] == 200:
                break
            time.sleep(0.1)
        print(f"rlc serve on a {args.size_mb} MiB tmpfs at {mount}; log {log.name}")
        # A solve that runs through the whole drill (progress rows every iteration).
        status, job = service.request("POST", "/api/v1/solves", small_problem(3000))
        long_id = job["id"]
        time.sleep(1.0)
        written = fill(mount / "filler")
        print(f"filled the disk: {written} bytes of filler")
        start = time.monotonic()
        answers = {}
        while time.monotonic() - start < args.full_seconds:
            ready = service.request("GET", "/readyz")[0]
            submitted = service.request("POST", "/api/v1/solves", small_problem(1))[0]
            answers[(ready, submitted)] = answers.get((ready, submitted), 0) + 1
            time.sleep(0.2)
        print("while full, (readyz, POST) answers:", {f"{k[0]}/{k[1]}": v for k, v in sorted(answers.items())})
        ready_status, ready_body = service.request("GET", "/readyz")
        print("readyz says:", ready_body.get("detail") if isinstance(ready_body, dict) else ready_body)
        os.remove(mount / "filler")
        freed = time.monotonic()
        ready_after = accepted_after = None
        while time.monotonic() - freed < 120 and (ready_after is None or accepted_after is None):
            if ready_after is None and service.request("GET", "/readyz")[0] == 200:
                ready_after = time.monotonic() - freed
            if accepted_after is None and service.request("POST", "/api/v1/solves", small_problem(1))[0] == 202:
                accepted_after = time.monotonic() - freed
            time.sleep(0.05)
        print(f"after the filler was deleted: /readyz 200 after {ready_after} s, a submission accepted after {accepted_after} s")
        # Every job must end; none may stay running.
        deadline = time.monotonic() + args.end_seconds
        while time.monotonic() < deadline:
            status, page = service.request("GET", "/api/v1/solves?limit=1000")
            states = [j["state"] for j in page["items"]] if status == 200 else []
            if states and all(s in ("succeeded", "failed", "cancelled") for s in states):
                break
            time.sleep(1)
        status, page = service.request("GET", "/api/v1/solves?limit=1000")
        summary = {}
        for j in page["items"]:
            key = (j["state"], j["attempts"], (j["error"] or "")[:90])
            summary[key] = summary.get(key, 0) + 1
        print("jobs at the end (state, attempts, error): count")
        for key, count in sorted(summary.items()):
            print(f"  {key}: {count}")
        long_job = service.request("GET", f"/api/v1/solves/{long_id}")[1]
        print(f"the solve that ran through the drill: {long_job['state']} after {long_job['attempts']} attempt(s)"
              f" {long_job['error'] or ''}")
        stuck = sum(count for key, count in summary.items() if key[0] in ("running", "queued"))
        return 1 if stuck else 0
    finally:
        if server is not None:
            os.killpg(server.pid, signal.SIGTERM)
            try:
                server.wait(60)
            except subprocess.TimeoutExpired:
                os.killpg(server.pid, signal.SIGKILL)
        subprocess.run(["umount", str(mount)], check=False)
        mount.rmdir()


if __name__ == "__main__":
    sys.exit(main())
