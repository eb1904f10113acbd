"""The desired joint trajectory q_des(t) of Assumption 1: smooth, bounded, at rest at the ends."""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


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
        1.875 |dq_k| / (speed_fraction v_k) (at least min_segment), scaled up to fill
        `duration` when that is longer.
        """
        W = np.asarray(waypoints, dtype=float)
        v = np.asarray(speed_limits, dtype=float)
        need = np.array([max(min_segment, float(np.max(1.875 * np.abs(W[:, i + 1] - W[:, i])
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
        x = (t - ts[i]) / d
        dq = W[:, i + 1] - W[:, i]
        s = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
        sd = x * x * (30.0 + x * (-60.0 + 30.0 * x)) / d
        sdd = x * (60.0 + x * (-180.0 + 120.0 * x)) / (d * d)
        return W[:, i] + dq * s, dq * sd, dq * sdd

    def sample(self, times):
        Q, V, A = (np.empty((len(times), self.n)) for _ in range(3))
        for k, t in enumerate(times):
            Q[k], V[k], A[k] = self.eval(t)
        return Q, V, A


@TemplateSystem.define("DesiredTrajectory_", T_list=[float, AutoDiffXd])
def DesiredTrajectory_(T):

    class Impl(LeafSystem_[T]):
        """Source of q_desired, v_desired, vdot_desired (Assumption 1)."""

        def _construct(self, trajectory, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.trajectory = trajectory
            self._last = (None, None)        # (t, (q, v, vdot)): the three ports share it
            n = trajectory.n
            self.q_desired = self.DeclareVectorOutputPort("q_desired", n, self.CalcQDesired)
            self.v_desired = self.DeclareVectorOutputPort("v_desired", n, self.CalcVDesired)
            self.vdot_desired = self.DeclareVectorOutputPort("vdot_desired", n,
                                                             self.CalcVdotDesired)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.trajectory, converter=converter)

        def _eval(self, context, k):
            t = context.get_time()
            t = t.value() if T == AutoDiffXd else t
            if self._last[0] != t:
                self._last = (t, self.trajectory.eval(t))
            return self._last[1][k]

        def CalcQDesired(self, context, output):
            output.SetFromVector(self._eval(context, 0))

        def CalcVDesired(self, context, output):
            output.SetFromVector(self._eval(context, 1))

        def CalcVdotDesired(self, context, output):
            output.SetFromVector(self._eval(context, 2))

    return Impl


DesiredTrajectory = DesiredTrajectory_[None]
