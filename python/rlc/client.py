"""A client of the rlc service (``rlc serve``), on the standard library's HTTP.

Every route of /api/v1/openapi.json is a method; submissions return the job (or sweep) status
document, ``wait`` follows a job to its end with a progress display, results come back as
``rlc.Result`` (a dict with ``.tape`` as numpy arrays). Error answers raise ``rlc.ApiError``
with the status and the JSON pointer of the field the server names.
"""

import json
import time
import urllib.error
import urllib.parse
import urllib.request

from .errors import ApiError
from .progress import TextProgress, job_text

FINAL_STATES = ("succeeded", "failed", "cancelled")


def _sweep_text(status):
    counts = status["counts"]
    done = counts["succeeded"] + counts.get("unverified", 0) + counts["failed"] + counts["cancelled"]
    text = f"{done}/{status['point_count']} points final  " + "  ".join(f"{k} {v}" for k, v in counts.items() if v)
    return text, done / max(1, status["point_count"])


class Client:
    """``Client("http://127.0.0.1:8080", token=None)``: the token is sent as a bearer token
    (the server requires one when it binds beyond loopback)."""

    def __init__(self, url="http://127.0.0.1:8080", token=None, timeout=60.0):
        self.url = url.rstrip("/")
        self.token = token
        self.timeout = timeout

    # -- transport -------------------------------------------------------------------------

    def _send(self, method, target, data, headers):
        """One HTTP exchange: (status, content type, body bytes), error statuses included."""
        request = urllib.request.Request(target, data=data, method=method, headers=headers)
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                return response.status, response.headers.get("Content-Type", ""), response.read()
        except urllib.error.HTTPError as e:
            return e.code, e.headers.get("Content-Type", ""), e.read()
        except urllib.error.URLError as e:
            raise ConnectionError(f"cannot reach {self.url}: {e.reason}") from None

    def _request(self, method, path, body=None, query=None, headers=None, raw=False):
        target = self.url + path
        if query:
            target += "?" + urllib.parse.urlencode({k: v for k, v in query.items() if v is not None})
        from . import _plain  # numpy arrays and scalars in a body become JSON
        data = None if body is None else json.dumps(_plain(body)).encode("utf-8")
        all_headers = {"Accept": "application/json"}
        if data is not None:
            all_headers["Content-Type"] = "application/json"
        if self.token:
            all_headers["Authorization"] = "Bearer " + self.token
        all_headers.update(headers or {})
        status, _, content = self._send(method, target, data, all_headers)
        if status >= 400:
            try:
                problem = json.loads(content.decode("utf-8"))
            except ValueError:
                problem = {"detail": content.decode("utf-8", "replace")}
            raise ApiError(status, problem)
        if raw:
            return content
        return json.loads(content.decode("utf-8")) if content else None

    # -- the service -----------------------------------------------------------------------

    def health(self):
        return self._request("GET", "/healthz")

    def models(self):
        """The model registry: names, parameters with defaults and bounds, states, terrain."""
        return self._request("GET", "/api/v1/models")["models"]

    def openapi(self):
        return self._request("GET", "/api/v1/openapi.json")

    def problem_schema(self):
        """The JSON Schema every problem is checked against (OpenAPI 3.0 dialect)."""
        return self._request("GET", "/api/v1/schemas/problem")

    def describe_model(self, model):
        """What a problem's `model` object is, before any solve: its state and input names, units
        and limits, terrain and drawing (a robot described by its links or a URDF document too)."""
        return self._request("POST", "/api/v1/models/describe", {"model": model})

    # -- solves ----------------------------------------------------------------------------

    def submit_solve(self, problem, warm_start=None, idempotency_key=None):
        """Queues a solve; returns its status document (``["id"]``). A warm start is a result."""
        if warm_start is not None:
            problem = dict(problem, initial_guess={"type": "result", "result": dict(warm_start)})
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else None
        return self._request("POST", "/api/v1/solves", body=problem, headers=headers)

    def solve(self, problem, warm_start=None, idempotency_key=None, progress=True):
        """Submits a solve, waits for it, and returns its result (``rlc.Result``; a failed solve's
        result too, with ``.message`` saying why)."""
        job = self.submit_solve(problem, warm_start, idempotency_key)
        limit = (problem.get("solver") or {}).get("max_iterations", 3000)  # the parser's default
        job = self.wait(job, progress=progress, max_iterations=limit)
        if job["state"] == "cancelled":
            raise ApiError(409, {"detail": f"solve {job['id']} was cancelled"})
        result = self.result(job["id"])
        result.message = job.get("error") or ""
        return result

    def solve_status(self, solve_id):
        return self._request("GET", f"/api/v1/solves/{solve_id}")

    def solves(self, state=None, model=None, page_size=50):
        """Every solve (newest first), following the cursor pagination."""
        cursor = None
        while True:
            page = self._request("GET", "/api/v1/solves",
                                 query={"state": state, "model": model, "limit": page_size, "cursor": cursor})
            yield from page["items"]
            cursor = page.get("next_cursor")
            if not cursor:
                return

    def result(self, solve_id):
        from . import Result
        return Result(self._request("GET", f"/api/v1/solves/{solve_id}/result"))

    def phase(self, solve_id):
        """Plot-ready phase-portrait data (the paper's Fig. 9; Fig. 6 for the SLIP)."""
        return self._request("GET", f"/api/v1/solves/{solve_id}/phase")

    def iterations(self, solve_id):
        """Every Ipopt iteration of the current attempt."""
        return self._request("GET", f"/api/v1/solves/{solve_id}/progress")["iterations"]

    def log(self, solve_id):
        return self._request("GET", f"/api/v1/solves/{solve_id}/log", raw=True).decode("utf-8")

    def cancel(self, job):
        """Cancels a queued or running solve or simulation (a status document or a solve id)."""
        return self._request("POST", self._self_link(job) + "/cancel")

    def delete(self, job):
        self._request("DELETE", self._self_link(job))

    # -- simulations -----------------------------------------------------------------------

    def submit_simulation(self, solve_id, walkers=20, steps=100, seed=1, index=None, terrain=None,
                          record_walkers=0, record_steps=10):
        """Queues rough-terrain walkers on a solved result. ``terrain``: (low, high) in the
        problem's unit, uniform; ``record_walkers`` of them return their trajectories."""
        body = {"solve_id": solve_id, "walkers": walkers, "steps": steps, "seed": seed}
        if index is not None:
            body["index"] = index
        if terrain is not None:
            body["terrain"] = {"low": terrain[0], "high": terrain[1]}
        if record_walkers:
            body["record"] = {"walkers": record_walkers, "steps": record_steps}
        return self._request("POST", "/api/v1/simulations", body=body)

    def simulate(self, solve_id, walkers=20, steps=100, seed=1, progress=True, **options):
        """Submits a simulation, waits, and returns its result (walkers, mean_steps, ...)."""
        job = self.wait(self.submit_simulation(solve_id, walkers, steps, seed, **options), progress=progress)
        if job["state"] != "succeeded":
            raise ApiError(409, {"detail": f"simulation {job['id']} {job['state']}: {job.get('error') or ''}"})
        return self.simulation_result(job["id"])

    def simulation_status(self, simulation_id):
        return self._request("GET", f"/api/v1/simulations/{simulation_id}")

    def simulations(self, solve_id=None, state=None, page_size=50):
        cursor = None
        while True:
            page = self._request("GET", "/api/v1/simulations",
                                 query={"solve_id": solve_id, "state": state, "limit": page_size, "cursor": cursor})
            yield from page["items"]
            cursor = page.get("next_cursor")
            if not cursor:
                return

    def simulation_result(self, simulation_id):
        return self._request("GET", f"/api/v1/simulations/{simulation_id}/result")

    # -- waiting ---------------------------------------------------------------------------

    def _self_link(self, job):
        if isinstance(job, dict):
            return job["links"]["self"]
        return f"/api/v1/solves/{job}"

    def _follow(self, link, final, text_of, progress, poll_seconds, timeout):
        """Polls link until final(status); progress: True for the text line on stderr, a
        callable for every status, False for silence."""
        display = TextProgress(link.split("/api/v1/")[-1]) if progress is True else None
        start = time.monotonic()
        try:
            while True:
                status = self._request("GET", link)
                if display:
                    display.update(*text_of(status))
                elif callable(progress):
                    progress(status)
                if final(status):
                    return status
                if timeout is not None and time.monotonic() - start > timeout:
                    raise TimeoutError(f"{link} still {status['state']} after {timeout} s")
                time.sleep(poll_seconds)
        finally:
            if display:
                display.close()

    def wait(self, job, progress=True, poll_seconds=0.5, timeout=None, max_iterations=None):
        """Polls a job (its status document, or a solve id) until it is final and returns its
        last status. ``progress``: True for a text line on stderr (state, Ipopt iteration,
        objective, violation, time; with ``max_iterations``, a bar of the iterations against
        that limit), a callable to receive every status, False for silence. Past ``timeout``
        seconds it raises TimeoutError."""
        def text_of(status):
            iteration = (status.get("progress") or {}).get("iteration")
            fraction = iteration / max_iterations if max_iterations and iteration is not None else None
            if status["state"] in FINAL_STATES and max_iterations:
                fraction = 1.0
            return job_text(status), fraction
        return self._follow(self._self_link(job), lambda s: s["state"] in FINAL_STATES, text_of, progress,
                            poll_seconds, timeout)

    # -- sweeps ----------------------------------------------------------------------------

    def submit_sweep(self, sweep):
        """Queues a sweep (a base problem over a grid or a list of overrides)."""
        return self._request("POST", "/api/v1/sweeps", body=sweep)

    def sweep(self, sweep_id):
        return self._request("GET", f"/api/v1/sweeps/{sweep_id}")

    def wait_sweep(self, sweep, progress=True, poll_seconds=1.0, timeout=None):
        """Polls a sweep (its status or id) until no point is open; the bar counts the points
        that are final."""
        sweep_id = sweep["id"] if isinstance(sweep, dict) else sweep
        return self._follow(f"/api/v1/sweeps/{sweep_id}", lambda s: s["state"] != "running", _sweep_text,
                            progress, poll_seconds, timeout)

    def sweep_table(self, sweep_id):
        """The sweep's table: ``["rows"]``, one per point (overrides, state, objective,
        mean_steps, survival, iterations, solve_seconds, warm_start_from)."""
        return self._request("GET", f"/api/v1/sweeps/{sweep_id}/result")

    # -- export ----------------------------------------------------------------------------

    def export(self, job, format="npz", table=None):
        """A solve's tape or a simulation's rollouts as CSV text or npz bytes (numpy.load reads
        it). ``job``: a status document or a solve id."""
        content = self._request("GET", self._self_link(job) + "/export", query={"format": format, "table": table},
                                raw=True)
        return content.decode("utf-8") if format == "csv" else content
