"""The in-process binding: the same JSON as the CLI, errors with the field's JSON pointer, a small
solve (12 knots, 3 samples: about a second) with progress, a warm start, a walk, and the tape's
interpolants against rlc's C++ ones."""

import json
import subprocess

import numpy as np
import pytest

import rlc
from rlc import _core
from support import BINARY, SOURCE, load, small_problem


@pytest.fixture(scope="module")
def solved():
    iterations = []
    result = rlc.solve(small_problem(), progress=iterations.append)
    return result, iterations


def test_models_is_the_registry():
    names = [m["name"] for m in rlc.models()]
    assert "compass_gait" in names and "slip" in names
    # With the reference laws the server adds to the viewer block (solver/reference_law.h).
    slip = next(m for m in rlc.models() if m["name"] == "slip")
    assert slip["viewer"]["laws"] == [{"name": "deadbeat", "label": "Leg-angle law (Fig. 7)"}]


def test_passive_is_what_the_cli_prints():
    path = "examples/compass_gait_passive.json"
    cli = json.loads(subprocess.run([BINARY, "passive", str(SOURCE / path)], check=True,
                                    capture_output=True, text=True).stdout)
    assert rlc.passive(load(path)) == cli


@pytest.mark.parametrize("edit, pointer", [
    (lambda p: p["terrain"]["distribution"].update(low=9), "/terrain/distribution/low"),
    (lambda p: p["lqr"].update(Q=[1, 2, 3]), "/lqr/Q"),
    (lambda p: p.update(colour="red"), "/colour"),
    (lambda p: p["transcription"].update(knots="34"), "/transcription/knots"),
    (lambda p: p["model"].update(name="hexapod"), "/model/name"),
])
def test_bad_input_raises_with_the_pointer(edit, pointer):
    problem = small_problem()
    edit(problem)
    with pytest.raises(rlc.InputError) as raised:
        rlc.solve(problem)
    assert raised.value.pointer == pointer
    assert str(raised.value).startswith(pointer)
    assert isinstance(raised.value, ValueError)


def test_what_json_cannot_hold_is_refused_by_pointer():
    problem = small_problem()
    problem["lqr"]["Q"] = [10, 10, 1, object()]
    with pytest.raises(rlc.InputError) as raised:
        rlc.solve(problem)
    assert raised.value.pointer == "/lqr/Q/3"


def test_numpy_values_are_json():
    problem = small_problem()
    problem["lqr"]["Q"] = np.array([10.0, 10.0, 1.0, 1.0])
    problem["terrain"]["nominal"] = np.float64(5.0)
    with pytest.raises(rlc.InputError) as raised:  # valid up to here: fails only on the bad field
        problem["transcription"]["knots"] = np.int64(2)
        rlc.solve(problem)
    assert raised.value.pointer == "/transcription/knots"


def test_solve_reports_progress_and_returns_a_result(solved):
    result, iterations = solved
    assert result.solved, result.message
    assert result["status"] == "solved" and result.message == ""
    assert iterations and iterations[-1]["iteration"] == result["solver"]["iterations"]
    assert set(iterations[0]) == {"iteration", "objective", "constraint_violation", "dual_infeasibility",
                                  "elapsed_seconds", "barrier", "regularization", "primal_step", "dual_step",
                                  "line_search_trials"}
    # Ipopt's first iterate has taken no step; every later one a fraction of a Newton step in (0, 1].
    assert all(0 < p["primal_step"] <= 1 and p["barrier"] > 0 for p in iterations[1:])
    assert len(result["tape"]["t"]) == 13


def test_progress_returning_false_stops_the_solve():
    seen = []
    result = rlc.solve(small_problem(), progress=lambda p: seen.append(p) or len(seen) < 3)
    assert len(seen) == 3
    assert not result.solved and result.message
    assert result["solver"]["status"] == "user_requested_stop"


def test_an_exception_in_the_callback_stops_the_solve_and_is_raised():
    def boom(p):
        raise ZeroDivisionError("from the callback")
    with pytest.raises(ZeroDivisionError):
        rlc.solve(small_problem(), progress=boom)


def test_a_warm_start_from_the_result_converges_at_once(solved):
    result, _ = solved
    again = rlc.solve(small_problem(), warm_start=result)
    assert again.solved
    assert again["initial_guess"]["type"] == "result"
    assert again["solver"]["iterations"] < result["solver"]["iterations"]
    assert again["objective_value"] == pytest.approx(result["objective_value"], rel=1e-4)


def test_simulate_walks_the_result_reproducibly(solved):
    result, _ = solved
    one = rlc.simulate(result, walkers=4, steps=20, seed=3, threads=1, record_walkers=1, record_steps=2)
    two = rlc.simulate(result, walkers=4, steps=20, seed=3, threads=2, record_walkers=1, record_steps=2)
    assert one == two
    assert one["walker_count"] == 4 and one["reference"] == "result"
    assert len(one["walkers"][0]["trajectory"]) == 2
    with pytest.raises(rlc.InputError) as raised:
        rlc.simulate(result, walkers=0)
    assert raised.value.pointer == "/walkers"
    with pytest.raises(rlc.InputError) as raised:
        rlc.simulate(result, terrain=(8, 2))
    assert raised.value.pointer == "/terrain/low"


def test_tape_arrays_are_the_result_s(solved):
    result, _ = solved
    tape = result.tape
    n = len(result["tape"]["t"])
    assert tape.t.shape == (n,) and tape.x.shape == (n, 4) and tape.u.shape == (n, 1) and tape.S.shape == (n, 4, 4)
    np.testing.assert_array_equal(tape.x, np.array(result["tape"]["x"]))
    np.testing.assert_array_equal(tape.S, np.array(result["tape"]["S"]))
    assert tape.state_names == ["stance", "swing", "stancedot", "swingdot"]
    assert tape.period == pytest.approx(result["nominal"]["period"])


def test_tape_interpolants_are_rlc_s(solved):
    result, _ = solved
    tape = result.tape
    # Between every pair of knots, at the knots, and beyond both ends (held there).
    inner = (tape.t[:-1, None] + np.diff(tape.t)[:, None] * np.array([0.1, 0.37, 0.5, 0.83])).ravel()
    times = np.concatenate([[tape.t[0] - 0.1], tape.t, inner, [tape.t[-1] + 0.1]])
    cpp = _core.tape_at(result, times.tolist())
    np.testing.assert_allclose(tape.state(times), cpp["x"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tape.state_rate(times), cpp["xdot"], rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(tape.input(times), cpp["u"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tape.cost_to_go(times), cpp["S"], rtol=1e-12, atol=1e-10)
    # A scalar time gives one state; the knots' values are the tape's.
    assert tape.state(tape.t[3]).shape == (4,)
    np.testing.assert_allclose(tape.state(tape.t[3]), tape.x[3], atol=1e-14)
    # The states' rates at the knots are the model's flow: the interpolant's derivative matches.
    np.testing.assert_allclose(tape.state_rate(tape.t[1:-1]), tape.xdot[1:-1], rtol=1e-10, atol=1e-10)
