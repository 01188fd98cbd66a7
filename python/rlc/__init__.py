"""rlc: robust limit cycles for legged locomotion on unknown terrain (Dai & Tedrake, CDC 2012).

In process (the C++ library, the same JSON as the command line, as dicts)::

    import json, rlc
    problem = json.load(open("examples/compass_gait_robust.json"))
    result = rlc.solve(problem, progress=True)      # an rlc.Result: a dict, with .tape
    walk = rlc.simulate(result, walkers=20, steps=100, seed=1)
    result.tape.state(0.1)                           # the tape's own cubic Hermite interpolant

Against a running service (``rlc serve``)::

    client = rlc.Client("http://127.0.0.1:8080", token=None)
    result = client.solve(problem)                   # submits, shows progress, waits

Bad input raises rlc.InputError (a ValueError) whose ``pointer`` names the field; the service's
error answers raise rlc.ApiError with the status and the pointer.
"""

import json as _json
import numbers as _numbers

from . import _core
from .client import Client
from .errors import ApiError, InputError
from .progress import TextProgress
from .tape import Tape

__version__ = _core.version
__all__ = ["solve", "simulate", "passive", "models", "problem_schema", "export", "load", "Result",
           "Tape", "Client", "InputError", "ApiError", "__version__"]


class Result(dict):
    """A solve's result JSON as a dict, with ``tape`` (numpy arrays and interpolants), ``solved``
    and ``message`` (why a solve failed; "" when it did not)."""

    def __init__(self, *args, message="", **kwargs):
        super().__init__(*args, **kwargs)
        self.message = message
        self._tape = None

    @property
    def solved(self):
        return self.get("status") == "solved"

    @property
    def tape(self):
        if self._tape is None:
            self._tape = Tape.from_result(self)
        return self._tape


def _plain(value, pointer=""):
    """The value as JSON-ready Python (numpy arrays and scalars become lists and numbers);
    anything else that JSON cannot hold is an InputError at its pointer."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise InputError(f"{pointer} has a key that is not a string ({key!r})", pointer)
            out[key] = _plain(item, pointer + "/" + key.replace("~", "~0").replace("/", "~1"))
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(item, f"{pointer}/{i}") for i, item in enumerate(value)]
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # numpy arrays and scalars
        return _plain(value.tolist(), pointer)
    if isinstance(value, _numbers.Integral):
        return int(value)
    if isinstance(value, _numbers.Real):
        return float(value)
    raise InputError(f"{pointer or 'the document'} must be JSON (got {type(value).__name__})", pointer,
                     f"must be JSON (got {type(value).__name__})")


def load(path):
    """Reads a JSON file: a problem, a result (as a Result), a sweep or a simulation."""
    with open(path, encoding="utf-8") as f:
        document = _json.load(f)
    if isinstance(document, dict) and "tape" in document and "problem" in document:
        return Result(document)
    return document


def solve(problem, warm_start=None, progress=None):
    """Solves a problem (a dict of the problem JSON) in this process and returns its Result.

    ``warm_start``: a previous result of the same model (other knots or samples are laid out on
    its cycle). ``progress``: None for silence, True for a text line on stderr, or a callable
    receiving a dict per Ipopt iteration (iteration, objective, constraint_violation,
    dual_infeasibility, elapsed_seconds, and Ipopt's barrier, regularization, primal_step,
    dual_step, line_search_trials) that may return False to stop the solve. Ctrl-C stops the solve
    too (KeyboardInterrupt). A solve that fails returns its result (``solved`` False, ``message``
    why); bad input raises InputError."""
    document = _plain(problem)
    if warm_start is not None:
        document = _core.with_warm_start(document, _plain(warm_start))
    display = None
    callback = progress
    if progress is True:
        display = TextProgress("solve")

        def callback(p):
            display.update(f"iteration {p['iteration']}  objective {p['objective']:.6e}  "
                           f"violation {p['constraint_violation']:.2e}  {p['elapsed_seconds']:.1f} s")
    elif progress is not None and not callable(progress):
        raise TypeError("progress must be None, True or a callable")
    try:
        outcome = _core.solve(document, callback)
    finally:
        if display:
            display.close()
    return Result(outcome["result"], message=outcome["message"])


def simulate(document, walkers=20, steps=100, seed=1, index=None, terrain=None, threads=0,
             record_walkers=0, record_steps=10):
    """Walks a result's tape (or a problem's passive cycle) on rough terrain, as ``rlc simulate``
    does: ``walkers`` walkers of up to ``steps`` steps, each with its own generator stream of
    ``seed`` (the same answer for any thread count). ``index``: "time" or "phase" (default the
    problem's); ``terrain``: (low, high) in the problem's unit, uniform; ``record_walkers``
    walkers keep their first ``record_steps`` steps' states. Returns the simulation JSON."""
    request = {"walkers": walkers, "steps": steps, "seed": seed}
    if index is not None:
        request["index"] = index
    if terrain is not None:
        if isinstance(terrain, dict):
            request["terrain"] = terrain
        else:
            low, high = terrain
            request["terrain"] = {"low": low, "high": high}
    if record_walkers:
        request["record"] = {"walkers": record_walkers, "steps": record_steps}
    return _core.simulate(_plain(document), _plain(request), int(threads))


def passive(problem):
    """The passive cycle of the problem's model on its nominal terrain: post-impact state,
    period, return-map eigenvalues (``rlc passive``)."""
    return _core.passive(_plain(problem))


def models():
    """The model registry, as GET /api/v1/models: names, parameters (defaults, bounds, units),
    states, inputs, terrain, drawing, and the viewer's words and tabs (with the reference laws)."""
    return _core.models()


def problem_schema():
    """The problem JSON's JSON Schema (OpenAPI 3.0 dialect: exclusive bounds are booleans), as the
    service publishes it at /api/v1/schemas/problem. The parser also checks what relates fields
    (low < high, ...), which a schema cannot say."""
    return _core.problem_schema()


def export(document, format="npz", table=None):
    """A result's tape and samples, or a simulation's walkers and recorded trajectories, as
    ``rlc export`` writes them: "csv" gives one table as text (``table``: tape or samples,
    walkers or trajectories; the first by default), "npz" every table as bytes that
    ``numpy.load(io.BytesIO(...))`` reads ("TABLE/COLUMN" arrays, and a result's t, x, u, S)."""
    if format == "csv":
        try:
            return _core.export_csv(_plain(document), table or "")
        except InputError as e:
            if e.pointer == "table":
                raise ValueError("table " + e.detail) from None
            raise
    if format == "npz":
        if table:
            raise ValueError("table is for csv; npz holds every table")
        return _core.export_npz(_plain(document))
    raise ValueError(f"format must be csv or npz (got {format!r})")
