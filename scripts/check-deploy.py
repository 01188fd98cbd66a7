#!/usr/bin/env python3
"""No Docker engine runs where CI does, so check what can be checked without one: the Dockerfile
parses (known instructions, continuation lines, a FROM first), every script it runs exists and is
the one CI runs, every file it copies from the build context exists; docker-compose.yml is valid
YAML whose service builds this Dockerfile and keeps the database on a named volume, and whose
"postgres" profile holds PostgreSQL (data on a named volume, a health check), an API server and a
worker service that `docker compose up --scale worker=N` can start N times (no published ports,
no container_name), both on a postgres:// store naming the database service; the runtime image
installs the client libraries the binary links (SQLite, libpq). Also: a .dockerignore keeps a
developer's build/, data/, node_modules and .git out of the context; a `# syntax=` line, if any, is
the very first; the build stage installs only install-deps.sh's groups for building and testing
(not Chromium, Node, a PostgreSQL server or clang); the health check asks the port RLC_PORT names.

    scripts/check-deploy.py [--root DIR]   (default: this repository)"""
import argparse
import fnmatch
import os
import re
import sys

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# What the build context must not bring (a developer's build/ breaks the image's CMake cache), as
# paths a .dockerignore pattern must match.
IGNORED = ("build", "data", ".git", "node_modules", "tests/browser/node_modules")
# install-deps.sh's groups the image's build stage may install.
BUILD_GROUPS = {"build", "check"}
INSTRUCTIONS = {"FROM", "RUN", "CMD", "LABEL", "EXPOSE", "ENV", "ADD", "COPY", "ENTRYPOINT", "VOLUME",
                "USER", "WORKDIR", "ARG", "ONBUILD", "STOPSIGNAL", "HEALTHCHECK", "SHELL"}


def fail(message):
    print(f"check-deploy: {message}", file=sys.stderr)
    sys.exit(1)


def dockerfile_instructions(path):
    logical, current = [], ""
    for raw in open(path, encoding="utf-8"):
        line = raw.rstrip("\n")
        if not current and (not line.strip() or line.lstrip().startswith("#")):
            continue
        if line.endswith("\\"):
            current += line[:-1] + " "
            continue
        logical.append(current + line)
        current = ""
    if current:
        fail("Dockerfile ends inside a continuation line")
    return logical


def check_dockerignore():
    path = os.path.join(ROOT, ".dockerignore")
    if not os.path.exists(path):
        fail(".dockerignore is missing: `COPY . .` would bring build/ (its CMake cache breaks the image's build), "
             "data/, node_modules and .git")
    patterns = [line.strip().rstrip("/") for line in open(path, encoding="utf-8")
                if line.strip() and not line.lstrip().startswith("#")]
    for name in IGNORED:
        if not any(fnmatch.fnmatch(name, p) or fnmatch.fnmatch(name, p.removeprefix("**/")) for p in patterns
                   if not p.startswith("!")):
            fail(f".dockerignore does not exclude {name}")


def check_build_stage(instructions, lines):
    syntax = [i for i, line in enumerate(lines) if re.match(r"#\s*syntax\s*=", line.strip(), re.I)]
    if syntax and syntax != [0]:
        fail("the Dockerfile's `# syntax=` line must be its very first line (a parser directive after a comment "
             "is an ordinary comment)")
    for line in instructions:
        if line.split()[0].upper() == "RUN" and "install-deps.sh" in line:
            groups = re.search(r"install-deps\.sh([^&|;]*)", line).group(1).split()
            if not groups:
                fail("the build stage runs install-deps.sh without groups: it would install Chromium, Node, "
                     "a PostgreSQL server and clang (name the groups: build check)")
            extra = set(groups) - BUILD_GROUPS
            if extra:
                fail(f"the build stage installs the groups {sorted(extra)}, which building rlc does not need")
    health = [line for line in instructions if line.split()[0].upper() == "HEALTHCHECK"]
    if not health or "RLC_PORT" not in health[-1] or re.search(r"\bCMD\s*\[", health[-1]):
        fail("the HEALTHCHECK must ask the port RLC_PORT names (shell form, e.g. ${RLC_PORT:-8080})")


def main():
    global ROOT
    parser = argparse.ArgumentParser()
    parser.add_argument("--root", default=ROOT)
    ROOT = os.path.abspath(parser.parse_args().root)
    check_dockerignore()
    instructions = dockerfile_instructions(os.path.join(ROOT, "Dockerfile"))
    check_build_stage(instructions, open(os.path.join(ROOT, "Dockerfile"), encoding="utf-8").read().splitlines())
    if not instructions or not instructions[0].split()[0].upper() == "FROM":
        fail("Dockerfile must start with FROM")
    scripts_run = set()
    for line in instructions:
        word = line.split()[0].upper()
        if word not in INSTRUCTIONS:
            fail(f"unknown Dockerfile instruction: {line[:60]}")
        if word == "RUN":
            scripts_run.update(re.findall(r"scripts/[\w.-]+", line))
        if word == "COPY" and "--from" not in line:
            for source in line.split()[1:-1]:
                if source != "." and not os.path.exists(os.path.join(ROOT, source)):
                    fail(f"Dockerfile copies {source}, which does not exist")
    for script in scripts_run:
        if not os.access(os.path.join(ROOT, script), os.X_OK):
            fail(f"Dockerfile runs {script}, which is not an executable script")
    ci = open(os.path.join(ROOT, ".ci", "run"), encoding="utf-8").read()
    test = open(os.path.join(ROOT, "scripts", "test.sh"), encoding="utf-8").read()
    for script in ("scripts/install-deps.sh", "scripts/build.sh"):
        if script not in scripts_run:
            fail(f"Dockerfile does not run {script}")
        if os.path.basename(script) not in test and script not in ci:
            fail(f"CI does not run {script}, which the Dockerfile runs")

    compose = yaml.safe_load(open(os.path.join(ROOT, "docker-compose.yml"), encoding="utf-8"))
    services = compose.get("services") or {}
    if "rlc" not in services:
        fail("docker-compose.yml has no rlc service")
    rlc = services["rlc"]
    build = rlc.get("build")
    context = build if isinstance(build, str) else (build or {}).get("context")
    if context != ".":
        fail("the rlc service must build the repository's Dockerfile")
    volumes = compose.get("volumes") or {}
    if not any(str(v).split(":")[0] in volumes and str(v).split(":")[1] == "/data" for v in rlc.get("volumes", [])):
        fail("the database (/data) must live on a named volume")
    env = rlc.get("environment") or {}
    for name in ("RLC_WORKERS", "RLC_CPU_SECONDS", "RLC_MEMORY_MB", "RLC_MAX_QUEUED", "RLC_TOKEN"):
        if name not in env:
            fail(f"docker-compose.yml does not pass {name}")
    runtime = [line for line in instructions if line.split()[0].upper() == "RUN" and "apt-get install" in line]
    for package in ("libsqlite3-0", "libpq5"):
        if not any(re.search(rf"\b{re.escape(package)}\b", line) for line in runtime[-1:]):
            fail(f"the runtime image does not install {package}, which the rlc binary links")

    check_postgres_profile(compose, services, volumes)
    print("check-deploy: Dockerfile and docker-compose.yml ok")


def check_postgres_profile(compose, services, volumes):
    profiled = {name: s for name, s in services.items() if "postgres" in (s.get("profiles") or [])}
    for name in ("postgres", "api", "worker"):
        if name not in profiled:
            fail(f"the postgres profile has no {name} service")
    if any("profiles" in services[name] for name in ("rlc",)):
        fail("the default rlc service must not need a profile (docker compose up)")
    db = profiled["postgres"]
    if not str(db.get("image", "")).startswith("postgres:"):
        fail("the postgres service must run a postgres image")
    if not any(str(v).split(":")[0] in volumes and str(v).split(":")[1] == "/var/lib/postgresql/data"
               for v in db.get("volumes", [])):
        fail("PostgreSQL's data must live on a named volume")
    if "test" not in (db.get("healthcheck") or {}):
        fail("the postgres service needs a health check (the others wait for it)")
    api, worker = profiled["api"], profiled["worker"]
    for name, service in (("api", api), ("worker", worker)):
        env = service.get("environment") or {}
        store = str(env.get("RLC_STORE", ""))
        if not re.match(r"postgres(ql)?://[^@/]*@postgres[:/]", store):
            fail(f"the {name} service must use a postgres:// RLC_STORE on the postgres service (got {store!r})")
        condition = ((service.get("depends_on") or {}).get("postgres") or {}).get("condition")
        if condition != "service_healthy":
            fail(f"the {name} service must wait for a healthy postgres")
        for key in ("RLC_CPU_SECONDS", "RLC_MEMORY_MB"):
            if key not in env:
                fail(f"the {name} service does not pass {key}")
    api_build = api.get("build")
    if (api_build if isinstance(api_build, str) else (api_build or {}).get("context")) != ".":
        fail("the api service must build the repository's Dockerfile")
    if "RLC_TOKEN" not in (api.get("environment") or {}):
        fail("the api service does not pass RLC_TOKEN")
    if not api.get("ports"):
        fail("the api service publishes no port")
    if worker.get("image") != api.get("image"):
        fail("the worker service must run the image the api service builds")
    command = worker.get("entrypoint") or worker.get("command") or []
    if isinstance(command, str):
        command = command.split()
    if command[:2] != ["rlc", "worker"]:
        fail(f"the worker service must run `rlc worker` (got {command!r})")
    # What stops --scale worker=N: a fixed host port or container name taken by the first replica.
    for key in ("ports", "container_name"):
        if key in worker:
            fail(f"the worker service sets {key}, so `docker compose up --scale worker=N` cannot start N")
    if not (worker.get("healthcheck") or {}).get("disable") and "test" not in (worker.get("healthcheck") or {}):
        fail("the worker service inherits the image's /healthz check, which only the API answers")


if __name__ == "__main__":
    main()
