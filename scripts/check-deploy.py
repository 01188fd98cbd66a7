#!/usr/bin/env python3
"""No Docker engine runs where CI does, so check what can be checked without one: the Dockerfile
parses (known instructions, continuation lines, a FROM first), every script it runs exists and is
the one CI runs, every file it copies from the build context exists; docker-compose.yml is valid
YAML whose service builds this Dockerfile and keeps the database on a named volume."""
import os
import re
import sys

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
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


def main():
    instructions = dockerfile_instructions(os.path.join(ROOT, "Dockerfile"))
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
    print("check-deploy: Dockerfile and docker-compose.yml ok")


if __name__ == "__main__":
    main()
