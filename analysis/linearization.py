"""Linearised stability of a closed-loop Drake system with Drake's own tools.

Receives built Drake systems and contexts; imports nothing of this project's diagrams
or systems. The error coordinates of spec section 2 relate to the plant state
x = [q; v] at fixed desired values by e = [q_des - q; (v_des - v) + alpha (q_des - q)],
so about any point de = T dx with T = [[-I, 0], [-alpha, -I]], and the error dynamics'
Jacobian is T A_x T^-1.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RealContinuousLyapunovEquation
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize


def error_coordinates(alpha):
    """T with de = T dx for x = [q; v] (see the module docstring)."""
    a = np.atleast_2d(np.asarray(alpha, dtype=float))
    n = a.shape[0]
    I = np.eye(n)
    return np.block([[-I, np.zeros((n, n))], [-a, -I]])


def state_indices(system, context, subsystem):
    """Indices of `subsystem`'s continuous state inside the diagram's state vector."""
    probe = context.Clone()
    xc = probe.get_mutable_continuous_state_vector()
    xc.SetFromVector(np.arange(xc.size(), dtype=float))
    sub = system.GetSubsystemContext(subsystem, probe)
    return sub.get_continuous_state_vector().CopyToVector().astype(int)


def _block(A, idx, what):
    """A restricted to idx, after checking that the other states do not feed idx."""
    others = np.setdiff1d(np.arange(A.shape[0]), idx)
    leak = float(np.max(np.abs(A[np.ix_(idx, others)]))) if others.size else 0.0
    if leak > 1e-9 * max(1.0, float(np.max(np.abs(A)))):
        raise ValueError(f"{what}: the states outside the plant feed the plant "
                         f"(largest coupling {leak:.3g}); cannot restrict to the plant")
    return A[np.ix_(idx, idx)]


def linearize_error_dynamics(system, context, plant_state_idx, alpha, tol=1e-6):
    """Drake's Linearize of the closed loop at an equilibrium, in error coordinates.

    Other continuous states (cost integrators) must not feed back into the plant;
    they are left out. Returns (A_e, A_x): the error and plant-state Jacobians.
    """
    lin = Linearize(system, context, input_port_index=InputPortSelection.kNoInput,
                    output_port_index=OutputPortSelection.kNoOutput,
                    equilibrium_check_tolerance=tol)
    Ax = _block(lin.A(), plant_state_idx, "Linearize")
    T = error_coordinates(alpha)
    return T @ Ax @ np.linalg.inv(T), Ax


def linearize_all(system, context, tol=1e-6):
    """Drake's Linearize of a continuous closed loop at an equilibrium: its A over every
    continuous state."""
    lin = Linearize(system, context, input_port_index=InputPortSelection.kNoInput,
                    output_port_index=OutputPortSelection.kNoOutput,
                    equilibrium_check_tolerance=tol)
    return lin.A()


def taylor_all(system, context):
    """FirstOrderTaylorApproximation's A over every continuous state, at any point."""
    return FirstOrderTaylorApproximation(system, context,
                                         input_port_index=InputPortSelection.kNoInput,
                                         output_port_index=OutputPortSelection.kNoOutput).A()


def feeding_states(A):
    """The states that feed the dynamics: repeatedly drop every state whose column of A is
    exactly zero (it changes no derivative, not even its own, e.g. the integral of a
    controller whose integral gain is 0). A is then block-triangular, each dropped state
    adds an eigenvalue 0 of its own, and the kept block has every other eigenvalue."""
    keep = np.arange(A.shape[0])
    while keep.size:
        sub = A[np.ix_(keep, keep)]
        inert = np.all(sub == 0.0, axis=0)
        if not inert.any():
            break
        keep = keep[~inert]
    return keep


def taylor_error_dynamics(system, context, plant_state_idx, alpha):
    """FirstOrderTaylorApproximation at any (non-equilibrium) point, in error coordinates."""
    aff = FirstOrderTaylorApproximation(system, context,
                                        input_port_index=InputPortSelection.kNoInput,
                                        output_port_index=OutputPortSelection.kNoOutput)
    Ax = _block(aff.A(), plant_state_idx, "FirstOrderTaylorApproximation")
    T = error_coordinates(alpha)
    return T @ Ax @ np.linalg.inv(T)


def sorted_eigenvalues(M):
    w = np.linalg.eigvals(M)
    return w[np.lexsort((np.round(w.imag, 9), np.round(w.real, 9)))]


def eigenvalue_distance(M1, M2):
    """Largest distance between the eigenvalues of M1 and M2, matched optimally."""
    from scipy.optimize import linear_sum_assignment
    a, b = np.linalg.eigvals(M1), np.linalg.eigvals(M2)
    C = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(C)
    return float(np.max(C[r, c]))


@dataclass
class Verdict:
    stable: bool
    spectral_abscissa: float
    offending: list = field(default_factory=list)   # eigenvalues with Re >= 0

    def text(self):
        if self.stable:
            return f"stable (spectral abscissa {self.spectral_abscissa:.6g})"
        return ("UNSTABLE: eigenvalues with non-negative real part "
                + ", ".join(f"{z.real:.6g}{z.imag:+.6g}j" for z in self.offending))


def verdict(M):
    w = np.linalg.eigvals(M)
    bad = sorted((complex(z) for z in w if z.real >= 0), key=lambda z: -z.real)
    return Verdict(stable=not bad, spectral_abscissa=float(np.max(w.real)), offending=bad)


def lyapunov_certificate(A_cl, W=None):
    """X solving A_cl' X + X A_cl = -W with Drake's RealContinuousLyapunovEquation."""
    W = np.eye(A_cl.shape[0]) if W is None else np.asarray(W, dtype=float)
    X = RealContinuousLyapunovEquation(A_cl, W)
    X = 0.5 * (X + X.T)
    return X, float(np.linalg.eigvalsh(X)[0])


def decrease_check(values, floor):
    """Largest increase of a sampled V(t) between consecutive samples while V > floor.

    Returns (strictly_decreasing, largest_increase, samples_checked)."""
    v = np.asarray(values, dtype=float)
    keep = v[:-1] > floor
    dv = np.diff(v)[keep]
    largest = float(np.max(dv)) if dv.size else float("-inf")
    return bool(dv.size and largest < 0), largest, int(dv.size)


def discrete_state(context):
    """The context's discrete state, every group concatenated in order."""
    xd = context.get_discrete_state()
    return np.concatenate([xd.get_vector(i).CopyToVector()
                           for i in range(xd.num_groups())]) if xd.num_groups() else np.zeros(0)


def set_discrete_state(context, x):
    xd = context.get_mutable_discrete_state()
    start = 0
    for i in range(xd.num_groups()):
        size = xd.get_vector(i).size()
        context.SetDiscreteState(i, x[start:start + size])
        start += size


def discrete_update(system, context, x=None):
    """x_(k+1) of the system's unique periodic discrete update from x (default: the
    context's), all groups concatenated."""
    ctx = context.Clone()
    if x is not None:
        set_discrete_state(ctx, np.asarray(x))
    nxt = system.EvalUniquePeriodicDiscreteUpdate(ctx)
    return np.concatenate([nxt.get_vector(i).CopyToVector() for i in range(nxt.num_groups())])


def discrete_update_jacobian(system, context):
    """d x_(k+1) / d x_k of Drake's own discrete update, by AutoDiffXd.

    Drake's Linearize takes a difference-equation system only (one discrete state
    group); a loop of a discrete plant and discrete sensors, holds or delays has one
    group per system, so this differentiates the same update the Simulator steps,
    through Drake's scalar conversion of the whole diagram.
    """
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

    ad = system.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    ctx.SetTime(context.get_time())
    x = discrete_state(context)
    xa = InitializeAutoDiff(x).ravel()
    xd = ctx.get_mutable_discrete_state()
    start = 0
    for i in range(xd.num_groups()):
        size = xd.get_vector(i).size()
        xd.get_mutable_vector(i).SetFromVector(xa[start:start + size])
        start += size
    nxt = ad.EvalUniquePeriodicDiscreteUpdate(ctx)
    y = np.concatenate([nxt.get_vector(i).CopyToVector() for i in range(nxt.num_groups())])
    return ExtractGradient(y)
