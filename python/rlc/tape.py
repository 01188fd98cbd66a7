"""A result's tape as numpy arrays, with the tape's own interpolants (solver/tape.cc).

Between knots the states and S are cubic Hermite, with the knots' rates (xdot = f(x, u), and
the Riccati rate of S), and the inputs are linear; before the first knot and after the last
everything is held at the end value. The rates are computed by rlc's C++ code (the same as
``rlc simulate`` reads a result with), so that these interpolants are the ones rlc walks.
"""

import numpy as np

from . import _core


def _hermite_weights(s, h):
    """Value and derivative weights of x_i, h xdot_i, x_i+1, h xdot_i+1 (h folded in)."""
    value = ((1 + 2 * s) * (1 - s) ** 2, s * (1 - s) ** 2 * h, s * s * (3 - 2 * s), s * s * (s - 1) * h)
    rate = (6 * s * (s - 1) / h, (1 - s) * (1 - 3 * s), -6 * s * (s - 1) / h, s * (3 * s - 2))
    return value, rate


class Tape:
    """Knot times ``t`` (n,), states ``x`` (n, nx) with rates ``xdot``, inputs ``u`` (n, nu),
    cost-to-go ``S`` (n, nx, nx) with rates ``Sdot``; ``state(t)``, ``input(t)`` and
    ``cost_to_go(t)`` accept a time or an array of times."""

    def __init__(self, t, x, xdot, u, S, Sdot, state_names=(), input_names=(),
                 post_impact_knot=0, pre_impact_knot=0):
        self.t = np.asarray(t, dtype=float)
        self.x = np.asarray(x, dtype=float)
        self.xdot = np.asarray(xdot, dtype=float)
        self.u = np.asarray(u, dtype=float)
        self.S = np.asarray(S, dtype=float)
        self.Sdot = np.asarray(Sdot, dtype=float)
        self.state_names = list(state_names)
        self.input_names = list(input_names)
        self.post_impact_knot = int(post_impact_knot)
        self.pre_impact_knot = int(pre_impact_knot)
        if self.t.ndim != 1 or self.t.size < 2 or np.any(np.diff(self.t) <= 0):
            raise ValueError("a tape needs at least 2 knots at increasing times")

    @classmethod
    def from_result(cls, result):
        knots = _core.tape_knots(result)
        nominal = result.get("nominal", {})
        model = result.get("model", {})
        return cls(knots["t"], knots["x"], knots["xdot"], knots["u"], knots["S"], knots["Sdot"],
                   model.get("state_names", ()), model.get("input_names", ()),
                   nominal.get("post_impact_knot", 0), nominal.get("pre_impact_knot", 0))

    @property
    def period(self):
        """The nominal cycle's duration: from the post-impact knot p0 to the pre-impact knot c0."""
        return self.t[self.pre_impact_knot] - self.t[self.post_impact_knot]

    def _locate(self, time):
        """The interval i of every time (clamped), s in [0, 1] within it, and the held ends."""
        time = np.asarray(time, dtype=float)
        i = np.clip(np.searchsorted(self.t, time, side="right") - 1, 0, self.t.size - 2)
        h = self.t[i + 1] - self.t[i]
        s = (time - self.t[i]) / h
        return time, i, s, h, time <= self.t[0], time >= self.t[-1]

    @staticmethod
    def _combine(weights, a, b, da, db):
        shape = (-1,) + (1,) * (a.ndim - 1)
        w = [np.reshape(wk, shape) for wk in weights]
        return w[0] * a + w[1] * da + w[2] * b + w[3] * db

    def _hermite(self, time, values, rates, derivative):
        time, i, s, h, before, after = self._locate(time)
        scalar = time.ndim == 0
        i, s, h = np.atleast_1d(i), np.atleast_1d(s), np.atleast_1d(h)
        value_w, rate_w = _hermite_weights(s, h)
        out = self._combine(rate_w if derivative else value_w, values[i], values[i + 1], rates[i], rates[i + 1])
        ends = rates if derivative else values
        out[np.atleast_1d(before)] = ends[0]
        out[np.atleast_1d(after)] = ends[-1]
        return out[0] if scalar else out

    def state(self, time):
        return self._hermite(time, self.x, self.xdot, derivative=False)

    def state_rate(self, time):
        return self._hermite(time, self.x, self.xdot, derivative=True)

    def cost_to_go(self, time):
        return self._hermite(time, self.S, self.Sdot, derivative=False)

    def input(self, time):
        time, i, s, _, before, after = self._locate(time)
        scalar = time.ndim == 0
        i, s = np.atleast_1d(i), np.atleast_1d(s)[:, None]
        out = (1 - s) * self.u[i] + s * self.u[i + 1]
        out[np.atleast_1d(before)] = self.u[0]
        out[np.atleast_1d(after)] = self.u[-1]
        return out[0] if scalar else out
