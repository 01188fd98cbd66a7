#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz targets into tests/fuzz/corpus/<target>/: the examples and
the error cases of tests/json_input_test.cc and tests/api_test.cc (the same edits of the same
problems), the result of a small solve and broken copies of it, and one HTTP request per route and
error case. Run it again after adding a case to those tests:
    python3 tests/fuzz/make_corpus.py
corpus/result/small_result.json (a real result: `rlc solve` of the small problem) is kept as is."""

import copy
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORPUS = ROOT / "tests" / "fuzz" / "corpus"


def write(target, name, text):
    path = CORPUS / target / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text.encode("utf-8", "surrogateescape") if isinstance(text, str) else text)


def load(name):
    return json.loads((ROOT / "examples" / name).read_text())


def pointer_set(doc, pointer, value):
    parts = [p.replace("~1", "/").replace("~0", "~") for p in pointer.split("/")[1:]]
    node = doc
    for p in parts[:-1]:
        node = node[int(p)] if isinstance(node, list) else node.setdefault(p, {})
    if isinstance(node, list):
        node[int(parts[-1])] = value
    else:
        node[parts[-1]] = value


def small():
    p = load("compass_gait_robust.json")
    p["transcription"]["knots"] = 20
    p["terrain"]["samples"]["count"] = 3
    return p


# (pointer, value) edits of the small problem, as in the tests' tables.
EDITS = [
    ("/model", "compass_gait"), ("/model/name", 5), ("/transcription/knots", "20"),
    ("/transcription/knots", 20.5), ("/transcription/knots", 1e300), ("/transcription/clearance", "yes"),
    ("/terrain/nominal", True), ("/lqr/Q", "diag"), ("/lqr/Q/2", "x"), ("/solver/tolerance", None),
    ("/transcription", []), ("/terrain/samples", 3), ("/solver/ipopt", {"mu_init": [1]}),
    ("/colour", "red"), ("/model/colour", "red"), ("/model/parameters", {"knee": 1.0}),
    ("/terrain/roughness", 1), ("/terrain/distribution/skew", 1), ("/lqr/S", [1]), ("/tracking/gain", 2),
    ("/transcription/knot", 20), ("/solver/threads", 4), ("/initial_guess/seed", 1),
    ("/model/name", "hexapod"), ("/model/parameters", {"mass_hip": -1.0}),
    ("/model/parameters", {"center_of_mass_leg": 1.5}), ("/model/input_limits", [30, -30]),
    ("/terrain/distribution/low", 9.0), ("/terrain/distribution/type", "lognormal"), ("/terrain/nominal", 1.0),
    ("/terrain/distribution/high", 80.0), ("/terrain/unit", "furlong"), ("/terrain/unit", "rad"),
    ("/terrain/parameter", "friction"), ("/terrain/samples/count", 0), ("/terrain/samples/rule", "random"),
    ("/terrain/samples/rule", "gauss_legendre"), ("/lqr/Q", [1, 2]), ("/lqr/Q/0", -1), ("/lqr/R/0", 0),
    ("/tracking/index", "space"), ("/tracking/index", "phase"), ("/objective", "fastest"),
    ("/objective", "worst_case_cost_to_go"), ("/objective", "effort"), ("/transcription/durations", "uniform_body"),
    ("/transcription/knots", 3), ("/transcription/clearance_margin", -0.1), ("/transcription/max_duration", 1e-9),
    ("/solver/max_iterations", 0), ("/solver/tolerance", 0), ("/solver/max_cpu_seconds", -1),
    ("/solver/ipopt", {"tol": 1e-3}), ("/solver/ipopt", {"mu_strategy": "adaptive", "max_soc": 4}),
    ("/initial_guess/type", "random"), ("/initial_guess", {"type": "result"}),
    ("/initial_guess", {"type": "result", "result": 3}), ("/initial_guess", {"type": "result", "result": {}}),
    ("/transcription/knots", 401), ("/terrain/samples/count", 26), ("/terrain/nominal", "5"),
    ("/terrain/distribution/low", None), ("/lqr/Q/3", 1e300), ("/lqr/Q/3", 5e-324),
    ("/terrain/distribution", {"type": "discrete", "values": [4.0, 5.0], "probabilities": [0.5, 0.6]}),
    ("/terrain/distribution", {"type": "discrete", "values": [4.0, 5.0], "probabilities": [1.5, -0.5]}),
    ("/terrain/distribution", {"type": "discrete", "values": [4.0, 5.0]}),
    ("/terrain/distribution", {"type": "discrete", "values": [5.0, 40.0]}),
    ("/terrain/distribution", {"type": "discrete", "values": []}),
    ("/terrain/distribution", {"type": "normal", "mean": 5.0, "stddev": 0.0, "low": 2.0, "high": 8.0}),
    ("/terrain/distribution", {"type": "normal", "mean": 5.0, "stddev": 1.0, "low": 2.0, "high": 8.0}),
    ("/terrain/distribution", {"type": "normal", "mean": 25.0, "stddev": 0.5, "low": 2.0, "high": 8.0}),
    ("/tracking", {"Q": [1, 1, 1, 1]}), ("/tracking", {"Q": [1, 1, 1, 1], "R": [2]}),
]

TEXTS = [
    '{"model": ', "hello", "", "[]", "null", '"compass_gait"', '{"model": {"name": "compass\udcff\udcfe"}}',
    '{"a": 1, "a": 2}', '{"nominal": 1e999}', "[-1e999]", '{"a": nan}', '{"a": 01}', "[" * 200 + "]" * 200,
    '{"model": {"name": "compass_gait"}, "model": {}}',
]


def problems():
    for name in sorted((ROOT / "examples").glob("*.json")):
        write("problem", "example_" + name.stem + ".json", name.read_text())
    for i, (pointer, value) in enumerate(EDITS):
        p = small()
        pointer_set(p, pointer, value)
        write("problem", f"edit_{i:03d}.json", json.dumps(p))
    for i, text in enumerate(TEXTS):
        write("problem", f"text_{i:03d}.json", text)


def results():
    path = CORPUS / "result" / "small_result.json"
    if not path.exists():
        raise SystemExit(f"{path} is missing: make it with `rlc solve` of the small problem")
    result = json.loads(path.read_text())
    broken = [
        ("/tape/t", []), ("/tape/t", [0, 0, 0]), ("/tape/x/0", [1, 2]), ("/tape/S/1", [[1]]),
        ("/nominal/post_impact_knot", -1), ("/nominal/pre_impact_knot", 100000), ("/nominal/pre_impact_knot", 1e300),
        ("/samples/0/projected_knot", 100000), ("/samples/0/pre_impact_knot", -5), ("/samples/0/pre_impact_state", [1]),
        ("/samples/0/post_impact_state", "x"), ("/samples", []), ("/samples", {}), ("/problem", {}),
        ("/problem/terrain/nominal", "five"), ("/tape", 3), ("/nominal", None), ("/solver/multipliers", {"constraints": [1]}),
        ("/nominal/activation_knot", 1e9), ("/samples/0/value_si", "s"), ("/samples/0/nominal", 1),
    ]
    for i, (pointer, value) in enumerate(broken):
        r = copy.deepcopy(result)
        pointer_set(r, pointer, value)
        write("result", f"broken_{i:03d}.json", json.dumps(r))
    write("result", "not_a_result.json", json.dumps(small()))


def request(method, target, body="", headers=()):
    head = f"{method} {target}\n" + "".join(f"{k}: {v}\n" for k, v in headers)
    return head + "\n" + body


def api():
    s = json.dumps(small())
    cases = [
        request("GET", "/healthz"), request("GET", "/readyz"), request("GET", "/api/v1/models"),
        request("GET", "/api/v1/openapi.json"), request("GET", "/"), request("HEAD", "/index.html"),
        request("POST", "/api/v1/solves", s), request("POST", "/api/v1/solves", s, [("Idempotency-Key", "k1")]),
        request("POST", "/api/v1/solves", s, [("Idempotency-Key", "k" * 201)]),
        request("GET", "/api/v1/solves?limit=2&state=succeeded&model=compass_gait"),
        request("GET", "/api/v1/solves?limit=0"), request("GET", "/api/v1/solves?cursor=zz"),
        request("GET", "/api/v1/solves?colour=red"), request("GET", "/api/v1/solves?state=lost"),
        request("GET", "/api/v1/solves/{solve}"), request("GET", "/api/v1/solves/{solve}/result"),
        request("GET", "/api/v1/solves/{solve}/log"), request("GET", "/api/v1/solves/{solve}/progress"),
        request("GET", "/api/v1/solves/{solve}/phase"), request("GET", "/api/v1/solves/{queued}/phase"),
        request("GET", "/api/v1/solves/{queued}/result"), request("POST", "/api/v1/solves/{queued}/cancel"),
        request("POST", "/api/v1/solves/{solve}/cancel"), request("DELETE", "/api/v1/solves/{solve}"),
        request("DELETE", "/api/v1/solves/{queued}"), request("GET", "/api/v1/solves/0123456789abcdef"),
        request("PUT", "/api/v1/solves"), request("GET", "/api/v1/nothing"),
        request("POST", "/api/v1/simulations", json.dumps({"solve_id": "{solve}", "walkers": 2, "steps": 3})),
        request("POST", "/api/v1/simulations",
                json.dumps({"solve_id": "{solve}", "walkers": 2, "steps": 3, "seed": 4, "index": "phase",
                            "terrain": {"low": 3, "high": 7}, "record": {"walkers": 1, "steps": 5}})),
        request("POST", "/api/v1/simulations", json.dumps({"solve_id": "{solve}", "terrain": {"low": -80, "high": 80}})),
        request("POST", "/api/v1/simulations", json.dumps({"solve_id": "{queued}"})),
        request("POST", "/api/v1/simulations", json.dumps({"solve_id": "{simulation}"})),
        request("POST", "/api/v1/simulations", json.dumps({"solve_id": "{solve}", "walkers": 500, "steps": 10001})),
        request("GET", "/api/v1/simulations?solve_id={solve}"), request("GET", "/api/v1/simulations/{simulation}"),
        request("GET", "/api/v1/simulations/{simulation}/result"),
        request("POST", "/api/v1/simulations/{simulation}/cancel"), request("DELETE", "/api/v1/simulations/{simulation}"),
        request("GET", "/../secret.txt"), request("GET", "/a/../../etc/passwd"), request("GET", "/..\\secret.txt"),
        request("GET", "//etc/passwd"), request("GET", "/js/../../README.md"), request("GET", "/index.html\0/../x"),
        request("POST", "/api/v1/solves", '{"model": '), request("POST", "/api/v1/solves", ""),
        request("POST", "/api/v1/solves", '{"a": 1, "a": 2}'), request("POST", "/api/v1/solves", "[" * 500),
        request("GET", "/api/v1/solves/\udcff\udcfe"),
    ]
    # Sweeps: a grid, a list, warm starts (good and refused) and reads.
    grid = [{"pointer": "/terrain/distribution/high", "values": [6, 7]}, {"pointer": "/lqr/R/0", "values": [1, 2]}]
    for body in ({"base": small(), "grid": grid},
                 {"base": small(), "grid": grid, "warm_start": {"along": "/terrain/distribution/high"}},
                 {"base": small(), "grid": grid, "warm_start": {"along": "/terrain/samples/count"}},
                 {"base": small(), "points": [{"/lqr/R/0": 2}], "warm_start": {"along": "/lqr/R/0"}},
                 {"base": small(), "points": [{"/terrain/distribution/high": 7}], "simulation": {"walkers": 2}}):
        cases.append(request("POST", "/api/v1/sweeps", json.dumps(body)))
    cases += [request("GET", "/api/v1/sweeps/0000000000000000"), request("GET", "/api/v1/sweeps/0000000000000000/result")]
    for i, (pointer, value) in enumerate(EDITS[:30]):
        p = small()
        pointer_set(p, pointer, value)
        cases.append(request("POST", "/api/v1/solves", json.dumps(p)))
    for i, case in enumerate(cases):
        write("api", f"request_{i:03d}.txt", case.encode("utf-8", "surrogateescape"))


if __name__ == "__main__":
    problems()
    results()
    api()
