"""The design model of a box corner (analysis.box_design.CornerModel) from the arm's
plants: the true arm of the corner under the law computed on the nominal model,
linearised along the scenario's desired trajectory by Drake's inverse dynamics."""

from __future__ import annotations

import numpy as np

from pydrake.multibody.tree import MultibodyForces

from baxter_nash.analysis.box_design import CornerModel
from baxter_nash.analysis.error_system import integral_error_system

SAMPLE_PERIOD_S = 0.05
STEP = 1e-6          # central differences in q and q'


class _Dynamics:
    """The torque a finalised plant needs for q'' at (q, q'): M q'' + C q' + g + D q'
    (Drake's inverse dynamics with the force elements, gravity and damping, applied)."""

    def __init__(self, plant):
        self.plant = plant
        self.ctx = plant.CreateDefaultContext()
        self.forces = MultibodyForces(plant)

    def _at(self, q, v):
        self.plant.SetPositions(self.ctx, q)
        self.plant.SetVelocities(self.ctx, v)

    def torque(self, q, v, vdot):
        self._at(q, v)
        self.plant.CalcForceElementsContribution(self.ctx, self.forces)
        return self.plant.CalcInverseDynamics(self.ctx, vdot, self.forces)

    def mass(self, q):
        self._at(q, np.zeros_like(q))
        return self.plant.CalcMassMatrix(self.ctx)

    def gravity(self, q):
        """g(q), the torque that holds the arm still."""
        self._at(q, np.zeros_like(q))
        return -self.plant.CalcGravityGeneralizedForces(self.ctx)


def _acceleration(law, arm, q, v, vdot_cmd):
    """The true arm's q'' under the law tau = law(q, v, vdot_cmd) (eq. (8))."""
    tau = law.torque(q, v, vdot_cmd)
    return np.linalg.solve(arm.mass(q), tau - arm.torque(q, v, np.zeros_like(q)))


def _jacobians(law, arm, q, v, a):
    """d q''/d q and d q''/d q' of the closed loop at (q_des, q_des', command a)."""
    n = q.size
    Jq, Jv = np.empty((n, n)), np.empty((n, n))
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = STEP
        Jq[:, j] = (_acceleration(law, arm, q + dq, v, a)
                    - _acceleration(law, arm, q - dq, v, a)) / (2 * STEP)
        Jv[:, j] = (_acceleration(law, arm, q, v + dq, a)
                    - _acceleration(law, arm, q, v - dq, a)) / (2 * STEP)
    return Jq, Jv


def corner_model(label, law_plant, arm_plant_, trajectory, times, alpha, x0, causes, signed=()):
    """CornerModel of the arm `arm_plant_` under the law on `law_plant` along `trajectory`.

    e1 = q_des - q, e2 = e1' + alpha e1: e2' = (q_des'' - q'') + alpha e2 - alpha^2 e1, and
    q'' = f(q, q', q_des'' - sum u) is linearised at e = 0 (module docstring of
    analysis.box_design). causes: {name: callable(arm, q, v) -> torque added at the joints};
    signed: the causes whose sign is unknown.
    """
    law, arm = _Dynamics(law_plant), _Dynamics(arm_plant_)
    A0, Bd = integral_error_system(alpha, trajectory.n)
    n = trajectory.n
    Q, V, Acc = trajectory.sample(times)
    k = len(times)
    A, B = np.empty((k, 3 * n, 3 * n)), np.empty((k, 3 * n, n))
    tau_ff, M_nom = np.empty((k, n)), np.empty((k, n, n))
    dist = {"model": np.empty((k, n)), **{c: np.empty((k, n)) for c in causes}}
    for i in range(k):
        q, v, a = Q[i], V[i], Acc[i]
        if i and np.array_equal(Q[i - 1], q) and np.array_equal(V[i - 1], v) \
                and np.array_equal(Acc[i - 1], a):          # held still: the same sample
            for array in (A, B, tau_ff, M_nom, *dist.values()):
                array[i] = array[i - 1]
            continue
        Mt, Mn = arm.mass(q), law.mass(q)
        Jq, Jv = _jacobians(law, arm, q, v, a)
        A[i] = A0
        # q - q_des = -e1 and q' - q_des' = -(e2 - alpha e1): e2' gains -(q'' - q_des'').
        A[i][2 * n:, n:2 * n] += Jq - alpha * Jv
        A[i][2 * n:, 2 * n:] += Jv
        B[i] = Bd @ np.linalg.solve(Mt, Mn)
        dist["model"][i] = a - _acceleration(law, arm, q, v, a)
        for name, torque in causes.items():
            dist[name][i] = -np.linalg.solve(Mt, torque(arm, q, v))
        tau_ff[i] = law.torque(q, v, a)
        M_nom[i] = Mn
    return CornerModel(label, np.asarray(times), A, B, dist, tau_ff, M_nom, x0, tuple(signed))
