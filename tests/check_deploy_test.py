#!/usr/bin/env python3
"""scripts/check-deploy.py on copies of the repository's deploy files: it passes on them as they
are, and fails, naming the problem, on each of the mistakes it exists to catch.

    python3 tests/check_deploy_test.py      (prints "N passed, N failed")
"""

import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FILES = ("Dockerfile", ".dockerignore", "docker-compose.yml", ".ci/run", "scripts/install-deps.sh",
         "scripts/build.sh", "scripts/test.sh")


def copy_deploy_files(target):
    for name in FILES:
        os.makedirs(os.path.join(target, os.path.dirname(name)), exist_ok=True)
        shutil.copy2(os.path.join(ROOT, name), os.path.join(target, name))
    # What the Dockerfile copies from the context must exist.
    for name in ("static", "examples"):
        os.makedirs(os.path.join(target, name), exist_ok=True)


def edit(path, old, new):
    text = open(path, encoding="utf-8").read()
    assert old in text, f"{old!r} not in {path}"
    open(path, "w", encoding="utf-8").write(text.replace(old, new))


def remove(path):
    os.remove(path)


# (name, change to the copied files, text the failure must contain); None: must pass.
CASES = [
    ("as in the repository", None, None),
    ("no .dockerignore", lambda d: remove(f"{d}/.dockerignore"), ".dockerignore is missing"),
    ("build/ not ignored", lambda d: edit(f"{d}/.dockerignore", "\nbuild/\n", "\n"), "does not exclude build"),
    ("node_modules not ignored",
     lambda d: edit(f"{d}/.dockerignore", "\nnode_modules/\n**/node_modules/\n", "\n"), "does not exclude node_modules"),
    (".git not ignored", lambda d: edit(f"{d}/.dockerignore", "\n.git\n", "\n"), "does not exclude .git"),
    ("syntax line not first",
     lambda d: edit(f"{d}/Dockerfile", "# syntax=docker/dockerfile:1\n", "# rlc\n# syntax=docker/dockerfile:1\n"),
     "very first line"),
    ("build stage installs every group",
     lambda d: edit(f"{d}/Dockerfile", "install-deps.sh build check", "install-deps.sh"), "without groups"),
    ("build stage installs the browser",
     lambda d: edit(f"{d}/Dockerfile", "install-deps.sh build check", "install-deps.sh build check browser"),
     "['browser']"),
    ("health check on a fixed port",
     lambda d: edit(f"{d}/Dockerfile", "${RLC_PORT:-8080}", "8080"), "RLC_PORT"),
]


def main():
    passed, failed = 0, 0
    for name, change, expected in CASES:
        with tempfile.TemporaryDirectory(prefix="rlc_check_deploy_") as d:
            copy_deploy_files(d)
            if change:
                change(d)
            run = subprocess.run([sys.executable, os.path.join(ROOT, "scripts/check-deploy.py"), "--root", d],
                                 capture_output=True, text=True)
            ok = run.returncode == 0 if expected is None else (run.returncode == 1 and expected in run.stderr)
            if ok:
                passed += 1
            else:
                failed += 1
                print(f"check_deploy_test: FAILED {name}: exit {run.returncode}, stderr {run.stderr.strip()!r}",
                      file=sys.stderr)
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
