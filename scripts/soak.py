#!/usr/bin/env python3
"""Soak test of the service under faults (python3 standard library only; loopback only).

Starts the real `rlc serve` on a free 127.0.0.1 port over a database in a temporary directory,
submits small solves and simulations (each with its own Idempotency-Key, retried with the same key
until the server answers), and meanwhile SIGKILLs worker processes and job processes at random
and, a few times, the server itself, restarting it on the same database. Then it stops the
faults, waits for the queue to drain, and checks:

  - every accepted submission (key -> job id) is in the database exactly once, with that id, and
    no job exists that was not accepted (nothing lost, nothing duplicated);
  - every job is in a final state (succeeded, failed, cancelled), and a failed job says why;
  - every succeeded job has its result, readable through the API, and only succeeded or failed
    jobs have one;
  - PRAGMA integrity_check is "ok".

Bounded in time (--duration of faults, then at most --drain seconds) and count (--jobs).
Prints the figures and exits 1 if any check fails.

    scripts/soak.py --duration 60                # the short version run by scripts/test.sh
    scripts/soak.py --duration 900 --jobs 600    # a longer soak (docs/RELIABILITY.md)
"""

import argparse
import http.client
import json
import os
import random
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FINAL = {"succeeded", "failed", "cancelled"}


def log(message):
    print("soak: " + message, file=sys.stderr, flush=True)


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def small_problem(rng):
    """The paper's example made small (tests/service_support.h), varied so that jobs differ."""
    with open(os.path.join(ROOT, "examples", "compass_gait_robust.json")) as f:
        problem = json.load(f)
    problem["transcription"]["knots"] = rng.choice([12, 16, 20])
    problem["terrain"]["samples"]["count"] = 3
    # Some solves are cut short by the iteration limit: they fail, with the reason, quickly.
    if rng.random() < 0.5:
        problem["solver"]["max_iterations"] = rng.randint(3, 40)
    problem["solver"]["max_cpu_seconds"] = 60
    return problem


class Client:
    def __init__(self, port):
        self.port = port

    def request(self, method, path, body=None, headers=None, timeout=10):
        """(status, parsed JSON or text) or None when the server did not answer."""
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            data = None if body is None else json.dumps(body).encode()
            hdrs = dict(headers or {})
            if data is not None:
                hdrs["Content-Type"] = "application/json"
            conn.request(method, path, body=data, headers=hdrs)
            response = conn.getresponse()
            text = response.read().decode("utf-8", "replace")
            try:
                return response.status, json.loads(text)
            except ValueError:
                return response.status, text
        except (OSError, http.client.HTTPException):
            return None
        finally:
            conn.close()


class Server:
    """`rlc serve` in a session of its own (so that cleanup can take its whole process group)."""

    def __init__(self, binary, directory, port, workers, lease):
        self.binary, self.directory, self.port, self.workers, self.lease = binary, directory, port, workers, lease
        self.process = None
        self.stderr = open(os.path.join(directory, "serve.err"), "ab")
        self.groups = []

    def start(self, timeout=30):
        args = [self.binary, "serve", "--bind", "127.0.0.1", "--port", str(self.port),
                "--db", os.path.join(self.directory, "rlc.db"), "--static", os.path.join(ROOT, "static"),
                "--workers", str(self.workers), "--cpu-seconds", "60", "--max-queued", "100000"]
        env = {k: v for k, v in os.environ.items() if not k.startswith("RLC_")}
        deadline = time.time() + timeout
        while time.time() < deadline:
            self.process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=self.stderr, env=env,
                                            start_new_session=True)
            self.groups.append(self.process.pid)
            while time.time() < deadline and self.process.poll() is None:
                answer = Client(self.port).request("GET", "/healthz", timeout=2)
                if answer and answer[0] == 200:
                    return
                time.sleep(0.05)
            # The port may still be held by the killed server's workers for a moment: again.
            if self.process.poll() is None:
                self.process.kill()
            self.process.wait()
            time.sleep(0.5)
        raise RuntimeError("rlc serve did not start; see " + os.path.join(self.directory, "serve.err"))

    def kill(self):
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()

    def stop(self):
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        # Whatever of any incarnation is left (workers of a killed server finishing a job).
        for group in self.groups:
            try:
                os.killpg(group, signal.SIGKILL)
            except OSError:
                pass
        self.stderr.close()


def children(pid):
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry) as f:
                stat = f.read()
            fields = stat[stat.rfind(")") + 2:].split()
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
        except (OSError, ValueError, IndexError):
            pass
    return out


def cmdline(pid):
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            return f.read().replace(b"\0", b" ").decode("utf-8", "replace")
    except OSError:
        return ""


def workers_of(server_pid):
    return [p for p in children(server_pid) if " worker " in cmdline(p)]


def inject_faults(server, args, rng, figures, stop, started, posting):
    """SIGKILLs a worker or a job process every --kill-every seconds on average, and the server
    itself --server-kills times at evenly spaced moments (restarting it at once)."""
    server_kill_times = [started + args.duration * (i + 1) / (args.server_kills + 1) for i in range(args.server_kills)]
    next_kill = time.time() + rng.expovariate(1.0 / args.kill_every)
    while not stop.is_set() and time.time() - started < args.duration:
        now = time.time()
        if server.process.poll() is not None:
            return  # the server died by itself (or did not restart): main() reports it
        if server_kill_times and now >= server_kill_times[0]:
            server_kill_times.pop(0)
            # Aim at a submission in flight, so that some are stored but never answered.
            posting.wait(timeout=2.0)
            server.kill()
            figures["server_kills"] += 1
            try:
                server.start()
            except RuntimeError as error:
                log(str(error))
                return
            figures["restarts"] += 1
        if now >= next_kill:
            next_kill = now + rng.expovariate(1.0 / args.kill_every)
            workers = workers_of(server.process.pid)
            jobs = [c for w in workers for c in children(w)]
            try:
                if jobs and rng.random() < 0.3:
                    os.kill(rng.choice(jobs), signal.SIGKILL)
                    figures["job_kills"] += 1
                elif workers:
                    os.kill(rng.choice(workers), signal.SIGKILL)
                    figures["worker_kills"] += 1
            except ProcessLookupError:
                pass  # it ended meanwhile
        time.sleep(0.05)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=120, help="seconds of submissions and faults")
    parser.add_argument("--jobs", type=int, default=300, help="at most this many submissions")
    parser.add_argument("--drain", type=float, default=300, help="at most this many seconds to drain the queue")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--server-kills", type=int, default=3, help="SIGKILLs of the server itself")
    parser.add_argument("--kill-every", type=float, default=4.0, help="mean seconds between worker kills")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--binary", default=os.path.join(ROOT, "build", "release", "server", "rlc"))
    parser.add_argument("--keep", action="store_true", help="keep the temporary directory")
    args = parser.parse_args()
    if not os.access(args.binary, os.X_OK):
        log("no binary at %s (scripts/build.sh release)" % args.binary)
        return 2

    rng = random.Random(args.seed)
    directory = tempfile.mkdtemp(prefix="rlc_soak_")
    port = free_port()
    server = Server(args.binary, directory, port, args.workers, 10)
    client = Client(port)
    accepted = {}   # idempotency key -> job id
    kinds = {}      # job id -> "solve" | "simulation"
    answers = {}    # status -> count, of every submission attempt
    figures = {"submitted": 0, "retries": 0, "repeats": 0, "worker_kills": 0, "job_kills": 0, "server_kills": 0, "restarts": 0}
    failures = []
    started = time.time()
    try:
        server.start()
        # The faults run beside the submissions, so that some requests meet a dying server.
        stop_faults = threading.Event()
        posting = threading.Event()  # set while a submission is on its way
        fault_thread = threading.Thread(target=inject_faults,
                                        args=(server, args, random.Random(args.seed + 1), figures, stop_faults, started, posting))
        fault_thread.start()
        succeeded_solves = []
        n = 0
        while time.time() - started < args.duration and fault_thread.is_alive():
            if n >= args.jobs:
                time.sleep(0.2)
                continue
            # Keep the queue short enough to drain in time (the faults go on meanwhile).
            ready = client.request("GET", "/readyz")
            if ready and ready[0] == 200 and ready[1].get("queued", 0) >= 3 * args.workers:
                time.sleep(0.2)
                continue
            # A submission: a simulation of a succeeded solve now and then, else a solve.
            key = "soak-%d-%d" % (args.seed, n)
            if succeeded_solves and rng.random() < 0.3:
                path, kind = "/api/v1/simulations", "simulation"
                body = {"solve_id": rng.choice(succeeded_solves), "walkers": 2, "steps": rng.randint(5, 40),
                        "seed": rng.randint(0, 1000)}
            else:
                path, kind, body = "/api/v1/solves", "solve", small_problem(rng)
            n += 1
            figures["submitted"] += 1
            deadline = time.time() + 60
            while True:
                posting.set()
                answer = client.request("POST", path, body, {"Idempotency-Key": key})
                posting.clear()
                status = answer[0] if answer else None
                answers[status] = answers.get(status, 0) + 1
                if status in (200, 202):
                    job_id = answer[1]["id"]
                    if status == 200:
                        figures["repeats"] += 1  # stored before, its answer lost to a kill
                    if key in accepted and accepted[key] != job_id:
                        failures.append("key %s answered with two jobs %s and %s" % (key, accepted[key], job_id))
                    accepted[key] = job_id
                    kinds[job_id] = kind
                    break
                if status is not None and status not in (429, 503):
                    failures.append("submission %s answered %s: %s" % (key, status, answer[1]))
                    break
                if time.time() > deadline:
                    failures.append("submission %s got no answer in 60 s" % key)
                    break
                figures["retries"] += 1
                time.sleep(0.2)
            # Learn which solves can be simulated.
            if n % 10 == 0:
                page = client.request("GET", "/api/v1/solves?state=succeeded&limit=20")
                if page and page[0] == 200:
                    succeeded_solves = [j["id"] for j in page[1]["items"]] or succeeded_solves
            time.sleep(rng.uniform(0.0, 0.1))
        stop_faults.set()
        fault_thread.join()
        fault_seconds = time.time() - started
        if server.process.poll() is not None:
            failures.append("the server is not running (it died, or did not restart); see serve.err")
            server.start()

        # Drain, without faults.
        log("faults over after %.0f s; draining" % fault_seconds)
        drain_start = time.time()
        states = {}
        while time.time() - drain_start < args.drain:
            states = {}
            pending = 0
            for job_id, kind in kinds.items():
                route = "/api/v1/solves/" if kind == "solve" else "/api/v1/simulations/"
                answer = client.request("GET", route + job_id)
                if answer and answer[0] == 200:
                    states[job_id] = answer[1]
                pending += not (answer and answer[0] == 200 and answer[1]["state"] in FINAL)
            if pending == 0:
                break
            time.sleep(1.0)
        drain_seconds = time.time() - drain_start

        # Every result of a succeeded job, through the API.
        for job_id, status in states.items():
            if status["state"] == "succeeded":
                route = "/api/v1/solves/" if kinds[job_id] == "solve" else "/api/v1/simulations/"
                answer = client.request("GET", route + job_id + "/result", timeout=30)
                if not answer or answer[0] != 200 or not isinstance(answer[1], dict):
                    failures.append("the result of succeeded job %s cannot be read" % job_id)
        server.stop()

        # The database itself.
        db = sqlite3.connect("file:%s?mode=ro" % os.path.join(directory, "rlc.db"), uri=True)
        rows = db.execute("SELECT id, kind, state, idempotency_key, error FROM jobs").fetchall()
        with_result = {r[0] for r in db.execute("SELECT job_id FROM results")}
        integrity = db.execute("PRAGMA integrity_check").fetchone()[0]
        db.close()
        by_key = {}
        for job_id, kind, state, key, error in rows:
            by_key.setdefault(key, []).append(job_id)
            if state not in FINAL:
                failures.append("job %s is %s, not final" % (job_id, state))
            if state == "failed" and not error:
                failures.append("failed job %s gives no reason" % job_id)
            if state == "succeeded" and job_id not in with_result:
                failures.append("succeeded job %s has no result" % job_id)
            if job_id in with_result and state not in ("succeeded", "failed"):
                failures.append("%s job %s has a result" % (state, job_id))
        lost = [k for k, job_id in accepted.items() if by_key.get(k) != [job_id]]
        unaccepted = [k for k in by_key if k not in accepted]
        for k in lost:
            failures.append("accepted %s -> %s, stored as %s" % (k, accepted[k], by_key.get(k)))
        for k in unaccepted:
            failures.append("job(s) %s stored for key %s that was never accepted" % (by_key[k], k))
        if integrity != "ok":
            failures.append("PRAGMA integrity_check: " + integrity)

        counts = {}
        for _, kind, state, _, _ in rows:
            counts["%s %s" % (kind, state)] = counts.get("%s %s" % (kind, state), 0) + 1
        report = {
            "seconds_with_faults": round(fault_seconds, 1),
            "seconds_to_drain": round(drain_seconds, 1),
            "workers": args.workers,
            "accepted": len(accepted),
            "stored": len(rows),
            "final_states": counts,
            "lost_or_duplicated": len(lost) + len(unaccepted),
            "integrity_check": integrity,
            "answers": {str(k): v for k, v in sorted(answers.items(), key=lambda kv: str(kv[0]))},
            **figures,
            "failures": len(failures),
        }
        print(json.dumps(report, indent=1))
        for f in failures[:50]:
            log("FAILED: " + f)
        return 1 if failures else 0
    finally:
        server.stop() if server.process else None
        if args.keep:
            log("kept " + directory)
        else:
            shutil.rmtree(directory, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
