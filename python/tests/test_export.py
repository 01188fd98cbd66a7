"""`rlc export` and rlc.export: a result's tape and samples, a simulation's walkers and recorded
trajectories, as CSV and as npz that numpy.load reads (a stored ZIP of .npy files written by rlc
itself, checked here by numpy and by zipfile's CRC check)."""

import csv
import io
import json
import subprocess
import zipfile

import numpy as np
import pytest

import rlc
from support import BINARY, small_problem


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    directory = tmp_path_factory.mktemp("export")
    result = rlc.solve(small_problem())
    walk = rlc.simulate(result, walkers=3, steps=4, seed=5, record_walkers=2, record_steps=2)
    (directory / "result.json").write_text(json.dumps(result))
    (directory / "walk.json").write_text(json.dumps(walk))
    return directory, result, walk


def run(*args):
    return subprocess.run([BINARY, "export", *map(str, args)], capture_output=True)


def test_npz_of_a_result_is_read_by_numpy(files):
    directory, result, _ = files
    done = run(directory / "result.json", "--format", "npz", "-o", directory / "result.npz")
    assert done.returncode == 0, done.stderr
    data = (directory / "result.npz").read_bytes()
    assert zipfile.ZipFile(io.BytesIO(data)).testzip() is None  # every member's CRC-32 holds
    npz = np.load(directory / "result.npz")  # no allow_pickle: plain arrays only
    tape = result.tape
    np.testing.assert_array_equal(npz["t"], tape.t)
    np.testing.assert_array_equal(npz["x"], tape.x)
    np.testing.assert_array_equal(npz["u"], tape.u)
    np.testing.assert_array_equal(npz["S"], tape.S)
    assert list(npz["state_names"]) == tape.state_names and npz["state_names"].dtype.kind == "U"
    assert npz["post_impact_knot"].shape == () and int(npz["post_impact_knot"]) == tape.post_impact_knot
    np.testing.assert_array_equal(npz["tape/swing"], tape.x[:, 1])
    np.testing.assert_array_equal(npz["tape/S_1_2"], tape.S[:, 1, 2])
    samples = result["samples"]
    np.testing.assert_array_equal(npz["samples/value"], [s["value"] for s in samples])
    assert npz["samples/nominal"].dtype == bool and list(npz["samples/nominal"]) == [s["nominal"] for s in samples]
    assert npz["samples/projected_knot"].dtype == np.int64
    # The binding writes the same bytes.
    assert rlc.export(result, "npz") == data


def test_npz_of_a_simulation_holds_the_rollouts(files):
    directory, _, walk = files
    done = run(directory / "walk.json", "--format", "npz")
    assert done.returncode == 0, done.stderr
    npz = np.load(io.BytesIO(done.stdout))
    np.testing.assert_array_equal(npz["walkers/steps"], [w["steps"] for w in walk["walkers"]])
    assert npz["walkers/survived"].dtype == bool
    states = [x for w in walk["walkers"] for step in w["trajectory"] for x in step["x"]]
    np.testing.assert_array_equal(npz["trajectories/x_3"], [x[3] for x in states])
    assert set(npz["trajectories/walker"]) == {0, 1}


def test_csv_tables_round_trip_the_numbers(files):
    directory, result, walk = files
    done = run(directory / "result.json", "--format", "csv")
    assert done.returncode == 0, done.stderr
    rows = list(csv.reader(io.StringIO(done.stdout.decode())))
    assert rows[0][:6] == ["t", "stance", "swing", "stancedot", "swingdot", "hip_torque"]
    assert rows[0][6] == "S_0_0" and len(rows[0]) == 6 + 16
    assert len(rows) == 1 + len(result["tape"]["t"])
    np.testing.assert_array_equal(np.array(rows[1:], dtype=float)[:, 1:5], result.tape.x)  # %.17g: exact
    samples = list(csv.DictReader(io.StringIO(rlc.export(result, "csv", table="samples"))))
    assert [float(s["cost"]) for s in samples] == [s["cost"] for s in result["samples"]]
    walkers = list(csv.DictReader(io.StringIO(run(directory / "walk.json", "--format", "csv").stdout.decode())))
    assert [int(w["steps"]) for w in walkers] == [w["steps"] for w in walk["walkers"]]


@pytest.mark.parametrize("args, message", [
    (["--format", "xml"], "--format must be csv or npz"),
    (["--format", "csv", "--table", "nope"], "--table must be one of tape, samples"),
    (["--format", "npz", "--table", "tape"], "--table is for csv"),
])
def test_bad_flags_exit_2(files, args, message):
    directory, _, _ = files
    done = run(directory / "result.json", *args)
    assert done.returncode == 2 and message in done.stderr.decode()


def test_a_document_that_is_neither_is_refused(tmp_path):
    (tmp_path / "problem.json").write_text(json.dumps(small_problem()))
    done = run(tmp_path / "problem.json", "--format", "csv")
    assert done.returncode == 2 and b"neither a solve result" in done.stderr
    with pytest.raises(rlc.InputError) as raised:
        rlc.export({"tape": {}, "problem": small_problem()}, "csv")
    assert raised.value.pointer.startswith("/tape")
