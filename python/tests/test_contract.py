"""The API contract: the OpenAPI document is valid OpenAPI 3.0 (the specification's own JSON
Schema, from Debian's openapi-specification package), its references resolve, and the real
responses of a running `rlc serve` (a small solve, its walk, a two-point sweep, exports and
errors) validate against the schemas it declares. rlc.Client is what makes the requests."""

import csv
import io
import json
import os
import re
import socket
import subprocess
import tempfile
import time
import urllib.request

import jsonschema
import numpy as np
import pytest

import rlc
from support import BINARY, SOURCE, draft4, load, pointer_of, small_problem

OPENAPI_SCHEMA = "/usr/share/openapi-specification/schemas/v3.0/schema.json"


class RecordingClient(rlc.Client):
    """A client that keeps every exchange, to be validated against the document."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.exchanges = []

    def _send(self, method, target, data, headers):
        status, content_type, content = super()._send(method, target, data, headers)
        self.exchanges.append((method, target, status, content_type, content))
        return status, content_type, content


@pytest.fixture(scope="module")
def server():
    with tempfile.TemporaryDirectory() as directory:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        log = open(os.path.join(directory, "serve.log"), "w")
        process = subprocess.Popen([BINARY, "serve", "--port", str(port), "--workers", "1",
                                    "--store", os.path.join(directory, "rlc.db"), "--static", str(SOURCE / "static")],
                                   stdout=log, stderr=subprocess.STDOUT)
        url = f"http://127.0.0.1:{port}"
        try:
            for _ in range(200):
                try:
                    urllib.request.urlopen(url + "/healthz", timeout=1).read()
                    break
                except OSError:
                    assert process.poll() is None, open(log.name).read()
                    time.sleep(0.05)
            yield url
        finally:
            process.terminate()
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            log.close()


@pytest.fixture(scope="module")
def document(server):
    return rlc.Client(server).openapi()


@pytest.fixture(scope="module")
def exchanges(server):
    """One walk through the API, every exchange recorded."""
    client = RecordingClient(server)
    client.health()
    client._request("GET", "/readyz")
    client.models()
    client.problem_schema()
    client.describe_model(load("examples/five_link_biped_stairs.json")["model"])
    problem = small_problem()
    job = client.submit_solve(problem, idempotency_key="contract-1")
    assert client.submit_solve(problem, idempotency_key="contract-1")["id"] == job["id"]  # 200, the same job
    seen = []
    job = client.wait(job, progress=seen.append, poll_seconds=0.1)
    assert job["state"] == "succeeded", job
    assert seen[-1]["state"] == "succeeded"
    result = client.result(job["id"])
    client.phase(job["id"])
    client.iterations(job["id"])
    client.log(job["id"])
    list(client.solves(page_size=1))
    simulation = client.wait(client.submit_simulation(job["id"], walkers=3, steps=5, seed=2, record_walkers=1,
                                                      record_steps=1), progress=False, poll_seconds=0.1)
    walk = client.simulation_result(simulation["id"])
    list(client.simulations(solve_id=job["id"]))
    exports = {f: client.export(job, f) for f in ("csv", "npz")}
    exports["trajectories"] = client.export(simulation, "csv", table="trajectories")
    sweep = client.submit_sweep({"base": problem, "grid": [{"pointer": "/lqr/R/0", "values": [1, 2]}],
                                 "simulation": {"walkers": 2, "steps": 5, "seed": 1}})
    sweep = client.wait_sweep(sweep, progress=False, poll_seconds=0.2)
    table = client.sweep_table(sweep["id"])
    # A sweep cancelled while it waits (the queue holds the points until the one worker is free).
    waiting = client.submit_sweep({"base": problem, "grid": [{"pointer": "/lqr/R/0", "values": [3, 4]}],
                                   "simulation": {"walkers": 2, "steps": 5, "seed": 1}})
    assert client._request("POST", f"/api/v1/sweeps/{waiting['id']}/cancel")["id"] == waiting["id"]
    client._request("GET", "/api/v1/examples")
    errors = {}
    for name, call in {
        "bad problem": lambda: client.submit_solve(dict(problem, colour="red")),
        "unknown solve": lambda: client.solve_status("0123456789abcdef"),
        "cancel a finished solve": lambda: client.cancel(job),
        "bad export format": lambda: client.export(job, "xml"),
        "bad simulation": lambda: client.submit_simulation(job["id"], walkers=0),
    }.items():
        with pytest.raises(rlc.ApiError) as raised:
            call()
        errors[name] = raised.value
    client.delete(simulation)
    return {"client": client, "job": job, "result": result, "walk": walk, "simulation": simulation,
            "exports": exports, "sweep": sweep, "table": table, "errors": errors}


def test_the_document_is_valid_openapi_3_0(document):
    with open(OPENAPI_SCHEMA, encoding="utf-8") as f:
        meta = json.load(f)
    problems = [f"{pointer_of(e)}: {e.message}" for e in jsonschema.Draft4Validator(meta).iter_errors(document)]
    assert problems == []
    assert document["openapi"].startswith("3.0")
    assert document["info"]["version"] == rlc.__version__


def test_every_reference_resolves_and_every_operation_is_named(document):
    refs = []

    def walk(node):
        if isinstance(node, dict):
            if "$ref" in node:
                refs.append(node["$ref"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)
    walk(document)
    schemas = document["components"]["schemas"]
    assert refs and all(r.startswith("#/components/schemas/") and r.split("/")[-1] in schemas for r in refs), refs
    operations = [op for item in document["paths"].values() for op in item.values()]
    ids = [op["operationId"] for op in operations]
    assert len(ids) == len(set(ids)) and all(ids)
    tags = {t["name"] for t in document["tags"]}
    assert all(op["tags"] and set(op["tags"]) <= tags for op in operations)
    for path, item in document["paths"].items():
        for op in item.values():
            declared = {p["name"] for p in op.get("parameters", []) if p["in"] == "path"}
            assert declared == set(re.findall(r"{(\w+)}", path)), path
            assert isinstance(op["responses"]["default"], dict)
    # Bearer tokens everywhere but the liveness probe.
    assert document["components"]["securitySchemes"]["bearer"] == {"type": "http", "scheme": "bearer",
                                                                   "description": "the server's --token"}
    assert document["security"] == [{"bearer": []}]
    public = [path for path, item in document["paths"].items() for op in item.values() if op.get("security") == []]
    assert public == ["/healthz"]
    # The error body is not called Problem (that is the problem JSON).
    assert "Error" in schemas and schemas["Problem"] == rlc.problem_schema()


def test_the_sweep_examples_are_sweep_requests(document):
    resolver = jsonschema.RefResolver("", draft4(document))
    check = jsonschema.Draft4Validator(draft4(document["components"]["schemas"]["SweepRequest"]), resolver=resolver)
    for path in sorted((SOURCE / "examples").glob("sweep_*.json")):
        sweep = json.loads(path.read_text())
        assert [f"{pointer_of(e)}: {e.message}" for e in check.iter_errors(sweep)] == [], path.name
        both = dict(sweep, points=[{"/lqr/R/0": 2}])  # grid and points: refused, as by the server
        assert list(check.iter_errors(both)), path.name


def _operation(document, method, target):
    path = target.split("?")[0].split("://", 1)[1].split("/", 1)[1]
    for pattern, item in document["paths"].items():
        if re.fullmatch(re.sub(r"{\w+}", "[^/]+", pattern), "/" + path) and method.lower() in item:
            return pattern, item[method.lower()]
    raise AssertionError(f"no operation for {method} {target}")


def test_every_response_validates_against_the_document(document, exchanges):
    resolver = jsonschema.RefResolver("", draft4(document))
    checked = set()
    for method, target, status, content_type, content in exchanges["client"].exchanges:
        pattern, op = _operation(document, method, target)
        response = op["responses"].get(str(status)) or op["responses"]["default"]
        media = content_type.split(";")[0].strip()
        if status == 204:
            assert content == b"" and "content" not in response
            continue
        assert media in response["content"], (method, target, status, content_type)
        schema = response["content"][media]["schema"]
        if media.endswith("json"):
            body = json.loads(content)
            errors = [f"{pointer_of(e)}: {e.message}"
                      for e in jsonschema.Draft4Validator(draft4(schema), resolver=resolver).iter_errors(body)]
            assert errors == [], (method, target, status, errors[:5])
        checked.add((op["operationId"], status))
    # The walk touched every operation but the deleting and cancelling of solves.
    touched = {operation for operation, _ in checked}
    every = {op["operationId"] for item in document["paths"].values() for op in item.values()}
    assert every - touched <= {"deleteSolve", "cancelSimulation", "getOpenApi", "getSimulation",
                               "getSweep", "deleteSimulation", "getSolve"}, every - touched
    assert {s for _, s in checked} >= {200, 202, 400, 404, 409, 422}


def test_errors_name_the_field(exchanges):
    errors = exchanges["errors"]
    assert errors["bad problem"].status == 422 and errors["bad problem"].pointer == "/colour"
    assert errors["bad simulation"].pointer == "/walkers"
    assert errors["unknown solve"].status == 404
    assert errors["cancel a finished solve"].status == 409
    assert errors["bad export format"].status == 400 and errors["bad export format"].pointer == "?format"


def test_results_come_back_with_the_tape_and_walk_as_in_process(exchanges):
    result = exchanges["result"]
    assert isinstance(result, rlc.Result) and result.solved
    assert result.tape.x.shape == (13, 4)
    np.testing.assert_allclose(result.tape.state(result.tape.t[2]), result["tape"]["x"][2], atol=1e-14)
    # The server's walk of the result is the binding's (the same seed: the same walkers).
    walk = exchanges["walk"]
    local = rlc.simulate(result, walkers=3, steps=5, seed=2, record_walkers=1, record_steps=1)
    assert walk["walkers"] == local["walkers"]


def test_exports_from_the_api(exchanges):
    result = exchanges["result"]
    npz = np.load(io.BytesIO(exchanges["exports"]["npz"]))
    np.testing.assert_array_equal(npz["t"], result.tape.t)
    np.testing.assert_array_equal(npz["S"], result.tape.S)
    rows = list(csv.reader(io.StringIO(exchanges["exports"]["csv"])))
    assert rows[0][:5] == ["t", "stance", "swing", "stancedot", "swingdot"] and len(rows) == 14
    trajectories = list(csv.DictReader(io.StringIO(exchanges["exports"]["trajectories"])))
    assert trajectories and {r["walker"] for r in trajectories} == {"0"}


def test_sweep_table(exchanges):
    assert exchanges["sweep"]["state"] in ("succeeded", "failed")
    rows = exchanges["table"]["rows"]
    assert [r["overrides"] for r in rows] == [{"/lqr/R/0": 1}, {"/lqr/R/0": 2}]


def test_the_default_progress_is_a_text_line(server, exchanges, capsys):
    client = rlc.Client(server)
    client.wait(exchanges["job"]["id"], max_iterations=3000)  # finished: one poll, one line, a full bar
    err = capsys.readouterr().err
    assert "solves/" + exchanges["job"]["id"] in err and "succeeded" in err and "[" + "#" * 24 + "]" in err
    client.wait_sweep(exchanges["sweep"]["id"])
    err = capsys.readouterr().err
    assert "2/2 points final" in err and "[" in err
