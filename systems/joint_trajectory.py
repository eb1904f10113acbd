"""The desired joint trajectory q_des(t) of Assumption 1: smooth, bounded, at rest at the ends."""

from __future__ import annotations

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.trajectories import PiecewisePolynomial


def _rest_to_rest(q_a, dq, x, d):
    """(q, v, vdot) of the quintic from q_a by dq over d at x = (t - t_a) / d: q_a + dq
    sigma(x) and its time derivatives (the class's docstring); for one time or, broadcast,
    for many (rows)."""
    s = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
    sd = x * x * (30.0 + x * (-60.0 + 30.0 * x)) / d
    sdd = x * (60.0 + x * (-180.0 + 120.0 * x)) / (d * d)
    return q_a + dq * s, dq * sd, dq * sdd


class SmoothJointTrajectory:
    """Rest-to-rest quintic segments through joint waypoints: C2, at rest at every knot.

    Between waypoints q_a (at t_a) and q_b (at t_b = t_a + d):
    q(t) = q_a + (q_b - q_a) sigma((t - t_a) / d), sigma(x) = 10x^3 - 15x^4 + 6x^5,
    whose first and second derivatives vanish at both ends, so position, velocity and
    acceleration are continuous everywhere (zero velocity and acceleration at each
    waypoint) and each joint moves monotonically between waypoints (no overshoot). The
    peak speed of a segment is 1.875 |q_b - q_a| / d. Before the first and after the
    last time the trajectory holds its end postures.
    """

    def __init__(self, times, waypoints):
        times = np.asarray(times, dtype=float)
        W = np.asarray(waypoints, dtype=float)
        if W.ndim != 2 or W.shape[1] != len(times):
            raise ValueError("waypoints: expected an (n_joints, n_times) array")
        if len(times) > 1 and not np.all(np.diff(times) > 0):
            raise ValueError("times: must be strictly increasing")
        self.times = times
        self.waypoints = W
        self.start_time = float(times[0])
        self.end_time = float(times[-1])

    @classmethod
    def constant(cls, q):
        return cls([0.0], np.asarray(q, dtype=float).reshape(-1, 1))

    @classmethod
    def through(cls, waypoints, speed_limits, duration, speed_fraction=0.5, min_segment=1.0):
        """Time the segments for `duration`, keeping every joint under speed_fraction of its limit.

        Each segment gets a length proportional to its slowest joint's need,
        1.875 |dq_k| / (speed_fraction v_k) (at least min_segment: a number, or one per
        segment), scaled up to fill `duration` when that is longer.
        """
        W = np.asarray(waypoints, dtype=float)
        v = np.asarray(speed_limits, dtype=float)
        floor = np.broadcast_to(np.asarray(min_segment, dtype=float), (W.shape[1] - 1,))
        need = np.array([max(floor[i], float(np.max(1.875 * np.abs(W[:, i + 1] - W[:, i])
                                                     / (speed_fraction * v))))
                         for i in range(W.shape[1] - 1)])
        if need.sum() < duration:
            need *= duration / need.sum()
        return cls(np.concatenate([[0.0], np.cumsum(need)]), W)

    @property
    def n(self):
        return self.waypoints.shape[0]

    @property
    def duration(self):
        return self.end_time - self.start_time

    def eval(self, t):
        """(q, v, vdot) at time t."""
        W, ts = self.waypoints, self.times
        if t <= ts[0] or len(ts) == 1:
            z = np.zeros(self.n)
            return W[:, 0].copy(), z, z.copy()
        if t >= ts[-1]:
            z = np.zeros(self.n)
            return W[:, -1].copy(), z, z.copy()
        i = int(np.searchsorted(ts, t, side="right")) - 1
        d = ts[i + 1] - ts[i]
        return _rest_to_rest(W[:, i], W[:, i + 1] - W[:, i], (t - ts[i]) / d, d)

    def sample(self, times):
        """(Q, V, A), each (len(times), n): `eval` at every time, at once (the same
        arithmetic in the same order, so the same numbers to the bit)."""
        t = np.asarray(times, dtype=float).reshape(-1)
        W, ts = self.waypoints, self.times
        Q = np.empty((len(t), self.n))
        V, A = np.zeros_like(Q), np.zeros_like(Q)
        if len(ts) == 1:
            Q[:] = W[:, 0]
            return Q, V, A
        before, after = t <= ts[0], t >= ts[-1]
        Q[before], Q[after] = W[:, 0], W[:, -1]
        inside = ~(before | after)
        t = t[inside]
        i = np.searchsorted(ts, t, side="right") - 1
        d = ts[i + 1] - ts[i]
        Q[inside], V[inside], A[inside] = _rest_to_rest(
            W[:, i].T, (W[:, i + 1] - W[:, i]).T, ((t - ts[i]) / d)[:, None], d[:, None])
        return Q, V, A

    def segment_coefficients(self, i):
        """(n, 6) coefficients in local time s = t - t_i, lowest degree first, of segment i."""
        d = self.times[i + 1] - self.times[i]
        q0, dq = self.waypoints[:, i], self.waypoints[:, i + 1] - self.waypoints[:, i]
        c = np.zeros((self.n, 6))
        c[:, 0] = q0
        c[:, 3:] = dq[:, None] * np.array([10.0 / d**3, -15.0 / d**4, 6.0 / d**5])
        return c

    def to_piecewise_polynomial(self, lead=0.0):
        """The stacked [q; v; vdot](t + lead) as a Drake PiecewisePolynomial (3n rows).

        The same quintics, differentiated exactly; Drake clamps t to the breaks, so it
        holds the end postures (at rest) before and after, like `eval`.
        """
        n = self.n
        if len(self.times) == 1:
            return PiecewisePolynomial(np.concatenate([self.waypoints[:, 0], np.zeros(2 * n)])
                                       .reshape(-1, 1))
        segments = []
        for i in range(len(self.times) - 1):
            seg = np.empty((3 * n, 1), dtype=object)
            for k, c in enumerate(self.segment_coefficients(i)):
                p = Polynomial(c)
                seg[k, 0], seg[n + k, 0] = p, p.Derivative(1)
                seg[2 * n + k, 0] = p.Derivative(2)
            segments.append(seg)
        return PiecewisePolynomial(segments, list(self.times - lead))
