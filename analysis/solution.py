"""Solutions of the coupled Riccati equations (spec section 3) and how they are accepted.

Both kinds share one interface, P_at(t), K_at(t) and A_cl_at(t), so that a caller never
asks which kind it holds: a `NashSolution` (infinite horizon, constant P_i) answers the
same matrices at every t, a `NashDRESolution` (finite horizon) the DRE's P_i(t).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from baxter_nash.analysis.lq_game import LQGame


class NashSolveError(RuntimeError):
    """No stabilising feedback Nash solution was reached; `attempts` says why."""

    def __init__(self, message, attempts=()):
        self.attempts = list(attempts)
        if self.attempts:
            message += "\n" + "\n".join(f"  - {a}" for a in self.attempts)
        super().__init__(message)


class SolverAttemptError(Exception):
    """One solution strategy ended without an acceptable answer (the message says how)."""


def spectral_abscissa(M):
    """Largest real part of the eigenvalues of M."""
    return float(np.max(np.linalg.eigvals(M).real))


class ConstantGains:
    """The time-invariant side of the common interface (attributes P, K, A_cl)."""

    time_varying = False

    @property
    def spectral_abscissa(self):
        return spectral_abscissa(self.A_cl)

    def P_at(self, t=0.0):
        return self.P

    def K_at(self, t=0.0):
        return self.K

    def A_cl_at(self, t=0.0):
        return self.A_cl


@dataclass
class NashSolution(ConstantGains):
    """A stabilising solution of the coupled AREs: P_i, K_i = R_ii^-1 B_i' P_i, A_cl.

    residual: the relative residual reached; tolerance: the one it was accepted at,
    max(tol, residual_floor), where residual_floor is what rounding allows at P (see
    LQGame.residual_floor).
    """

    P: list
    K: list
    A_cl: np.ndarray
    residual: float
    iterations: int
    method: str
    tolerance: float
    residual_floor: float
    attempts: list = field(default_factory=list)


def accepted_tolerance(game: LQGame, P, tol):
    """(tolerance, floor): the residual target at P, never below what rounding allows."""
    floor = game.residual_floor(P)
    return max(tol, floor), floor


def accept_solution(game: LQGame, P, tol, iterations, method, label, attempts=()):
    """The NashSolution of P, or SolverAttemptError when P is not finite, stabilising
    and within tolerance (`label` names the strategy in the message)."""
    if any(not np.all(np.isfinite(p)) for p in P):
        raise SolverAttemptError(f"{label}: non-finite iterate")
    P = [0.5 * (p + p.T) for p in P]
    K = game.gains(P)
    A_cl = game.closed_loop(K)
    alpha = spectral_abscissa(A_cl)
    if alpha >= 0:
        raise SolverAttemptError(f"{label}: reached a non-stabilising solution "
                                 f"(spectral abscissa {alpha:.6g})")
    res = game.relative_residual(P)
    tolerance, floor = accepted_tolerance(game, P, tol)
    if res > tolerance:
        raise SolverAttemptError(f"{label}: relative residual {res:.3g} above the tolerance "
                                 f"{tolerance:.3g}")
    return NashSolution(P=P, K=K, A_cl=A_cl, residual=res, iterations=iterations,
                        method=method, tolerance=tolerance, residual_floor=floor,
                        attempts=list(attempts))


@dataclass
class NashDRESolution:
    """Finite-horizon feedback Nash solution: P_i(t), K_i(t) on [0, horizon], P_i(horizon) = 0.

    `dense(tau)` is the backward integration's dense output in tau = horizon - t, the N
    matrices stacked row-major.
    """

    game: LQGame
    horizon: float
    dense: object
    steps: np.ndarray

    time_varying = True

    @property
    def times(self):
        """The integration's step times, in t (ascending)."""
        return self.horizon - self.steps[::-1]

    def P_at(self, t):
        t = float(t)
        if not (-1e-12 <= t <= self.horizon * (1 + 1e-12)):
            raise ValueError(f"t: {t} is outside [0, {self.horizon}]")
        y = self.dense(min(max(self.horizon - t, 0.0), self.horizon))
        n = self.game.n
        return [0.5 * (p + p.T) for p in y.reshape(self.game.N, n, n)]

    def K_at(self, t):
        return self.game.gains(self.P_at(t))

    def A_cl_at(self, t):
        return self.game.closed_loop(self.K_at(t))
