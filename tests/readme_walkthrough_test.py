#!/usr/bin/env python3
"""The README's curl walk-through, run as written against a real `rlc serve`.

Every `curl` command in README.md's ```sh blocks is run in README order, with curl itself (and
--fail-with-body, so that an HTTP error fails the test), from a temporary directory whose
examples/ holds small versions of the example files the commands name (the same fields, fewer
knots and samples, so a solve takes seconds). Only three things are replaced: the host and port
(`http://127.0.0.1:8080` becomes a free loopback port), and the placeholders `ID` and `SIM`,
which become the ids the preceding submissions returned. Before a command reads a job's result,
the test waits until the job has ended. A POST that sends a body must declare
`Content-Type: application/json` (curl's --data alone sends a form type).

    python3 tests/readme_walkthrough_test.py [--binary build/release/server/rlc]

Exits 0 and prints "N passed, 0 failed" when every command succeeded.
"""

import argparse
import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README_BASE = "http://127.0.0.1:8080"
FINAL = {"succeeded", "failed", "cancelled"}


def log(message):
    print("readme-walkthrough: " + message, file=sys.stderr, flush=True)


def readme_curl_commands(text):
    """The curl commands of the ```sh blocks, continuation lines joined, as argument lists."""
    commands = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        logical, current = [], ""
        for line in block.splitlines():
            if line.endswith("\\"):
                current += line[:-1] + " "
                continue
            logical.append(current + line)
            current = ""
        for line in logical:
            if line.lstrip().startswith("curl "):
                commands.append(shlex.split(line, comments=True))
    return commands


def shrink_problem(problem):
    """The example made small (tests/service_support.h's SmallProblem): 20 knots, 3 samples."""
    problem = json.loads(json.dumps(problem))
    problem.setdefault("transcription", {})["knots"] = 20
    problem.setdefault("terrain", {}).setdefault("samples", {})["count"] = 3
    problem.setdefault("solver", {})["max_cpu_seconds"] = 120
    return problem


def shrink_example(path):
    """A small version of an example file: a problem, or a sweep with two points."""
    with open(path, encoding="utf-8") as f:
        document = json.load(f)
    if "base" in document:
        document["base"] = shrink_problem(document["base"])
        document.pop("warm_start", None)
        if "grid" in document:
            document["grid"] = [{"pointer": document["grid"][0]["pointer"],
                                 "values": document["grid"][0]["values"][:2]}]
        if "points" in document:
            document["points"] = document["points"][:2]
        if "simulation" in document:
            document["simulation"].update({"walkers": 2, "steps": 10})
        # Its points may fail: the walk-through reads the table, whatever the points' outcome.
        document["base"]["solver"]["max_iterations"] = 100
        return document
    return shrink_problem(document)


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get_json(url):
    with urllib.request.urlopen(url, timeout=10) as response:
        return json.load(response)


def wait_until_final(base, kind, job_id, timeout=180):
    """Polls GET /api/v1/<kind>/<id> until the job has ended; returns its state."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = get_json(f"{base}/api/v1/{kind}/{job_id}")["state"]
        if state in FINAL:
            return state
        time.sleep(0.2)
    raise RuntimeError(f"{kind} {job_id} still running after {timeout} s")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--binary", default=os.path.join(ROOT, "build/release/server/rlc"))
    parser.add_argument("--readme", default=os.path.join(ROOT, "README.md"))
    args = parser.parse_args()
    commands = readme_curl_commands(open(args.readme, encoding="utf-8").read())
    if not commands:
        log("README has no curl commands")
        return 1

    failures = []
    for command in commands:
        sends_body = any(a in ("--data", "-d", "--data-binary", "--data-raw") or a.startswith("--data") for a in command)
        if sends_body and not any(re.fullmatch(r"content-type:\s*application/json", a, re.I) for a in command):
            failures.append(f"{shlex.join(command)}: sends a body without -H 'Content-Type: application/json'")

    work = tempfile.mkdtemp(prefix="rlc_readme_")
    server = None
    passed = 0
    try:
        os.makedirs(os.path.join(work, "examples"))
        for command in commands:
            for a in command:
                if a.startswith("@"):
                    source = os.path.join(ROOT, a[1:])
                    target = os.path.join(work, a[1:])
                    if not os.path.exists(target):
                        with open(target, "w", encoding="utf-8") as f:
                            json.dump(shrink_example(source), f)
        port = free_port()
        base = f"http://127.0.0.1:{port}"
        server_log = open(os.path.join(work, "server.log"), "w")
        server = subprocess.Popen([args.binary, "serve", "--port", str(port), "--store", os.path.join(work, "rlc.db"),
                                   "--workers", "1", "--static", os.path.join(ROOT, "static")],
                                  cwd=work, stdout=server_log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 30
        while True:
            try:
                get_json(base + "/healthz")
                break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError("the server did not answer /healthz")
                time.sleep(0.1)

        ids = {}  # "solves", "simulations", "sweeps" -> the id the last submission returned
        for command in commands:
            argv = []
            for a in command:
                a = a.replace(README_BASE, base)
                a = re.sub(r"/(solves|simulations|sweeps)/(ID|SIM)\b",
                           lambda m: f"/{m.group(1)}/{ids.get(m.group(1), m.group(2))}", a)
                a = a.replace('"solve_id": "ID"', f'"solve_id": "{ids.get("solves", "ID")}"')
                argv.append(a)
            url = next(a for a in argv if a.startswith(base))
            # A sweep's table is readable while it runs; a job's result only once it has ended.
            reads = re.search(r"/api/v1/(solves|simulations)/([^/]+)/(result|phase)$", url)
            if reads:
                wait_until_final(base, reads.group(1), reads.group(2))
            shown = shlex.join(command)
            run = subprocess.run(["curl", "--fail-with-body", "-sS"] + argv[1:], cwd=work, capture_output=True, text=True,
                                 timeout=60)
            if run.returncode != 0:
                failures.append(f"{shown}: curl exit {run.returncode}: {run.stderr.strip()} {run.stdout[:300]}")
                continue
            try:
                body = json.loads(run.stdout)
            except json.JSONDecodeError:
                failures.append(f"{shown}: the answer is not JSON: {run.stdout[:200]}")
                continue
            posted = re.search(r"/api/v1/(solves|simulations|sweeps)$", url)
            if posted and "-X" in argv and argv[argv.index("-X") + 1] == "POST":
                ids[posted.group(1)] = body["id"]
            passed += 1
            log(f"ok: {shown}")
    finally:
        if server is not None:
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(timeout=30)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
            if failures:
                sys.stderr.write(open(os.path.join(work, "server.log")).read()[-3000:])
        shutil.rmtree(work, ignore_errors=True)

    for f in failures:
        log("FAILED: " + f)
    print(f"{passed} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
