"""Certificates of a feedback Nash solution and players' costs (spec section 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.lyapunov import policy_evaluation
from baxter_nash.analysis.solution import accepted_tolerance


def cost_matrices(game: LQGame, gains):
    """X_i with J_i = 1/2 e0' X_i e0 under u_j = -K_j e, or None when A_cl is not Hurwitz.

    X_i solves A_cl' X_i + X_i A_cl + Q_i + sum_j K_j' R_ij K_j = 0.
    """
    return policy_evaluation(game, gains)


def game_cost(game: LQGame, gains, e0):
    """Each player's infinite-horizon cost 1/2 e0' X_i e0 under the gains (inf if unstable)."""
    gains = [np.atleast_2d(np.asarray(k, dtype=float)) for k in gains]
    if len(gains) != game.N:
        raise ValueError(f"gains: expected {game.N} gain matrices, got {len(gains)}")
    for i, (K, B) in enumerate(zip(gains, game.B)):
        if K.shape != (B.shape[1], game.n):
            raise ValueError(f"gains[{i}]: shape {K.shape}, expected ({B.shape[1]}, {game.n})")
    e0 = np.asarray(e0, dtype=float).reshape(-1)
    if e0.shape != (game.n,):
        raise ValueError(f"e0: length {e0.size}, expected {game.n}")
    X = cost_matrices(game, gains)
    if X is None:
        return [float("inf")] * game.N
    return [0.5 * float(e0 @ Xi @ e0) for Xi in X]


def best_response(game: LQGame, gains, i):
    """Player i's optimal reply to the others' frozen gains: (P, K) of a one-player CARE.

    The problem (A - sum_{j != i} B_j K_j, B_i), state weight Q_i + sum_{j != i} K_j' R_ij K_j,
    input weight R_ii (spec section 3), solved with scipy's CARE solver.
    """
    Ai = game.A - sum(game.B[j] @ gains[j] for j in range(game.N) if j != i)
    Qi = game.Q[i] + sum(gains[j].T @ game.R[i][j] @ gains[j] for j in range(game.N) if j != i)
    X = sla.solve_continuous_are(Ai, game.B[i], 0.5 * (Qi + Qi.T), game.R[i][i])
    K = np.linalg.solve(game.R[i][i], game.B[i].T @ X)
    return 0.5 * (X + X.T), K


@dataclass
class NashCertificate:
    residuals: list            # largest |entry| of each player's ARE residual
    relative_residual: float
    residual_floor: float      # what rounding allows at P (LQGame.residual_floor)
    tolerance: float           # max(tol, residual_floor): the residual must be within it
    stabilising: bool
    spectral_abscissa: float
    best_response_gap: list    # ||P_i - P_i^BR|| / ||P_i|| per player
    deviation_min_increase: list  # smallest eigenvalue of X_i(deviated) - P_i seen, per player
    deviation_trials: int
    deviation_never_lower: bool

    @property
    def ok(self):
        return (self.stabilising and self.deviation_never_lower
                and self.relative_residual <= self.tolerance
                and max(self.best_response_gap) < 1e-6)

    def as_dict(self):
        return dict(residuals=self.residuals, relative_residual=self.relative_residual,
                    residual_floor=self.residual_floor, tolerance=self.tolerance,
                    stabilising=self.stabilising, spectral_abscissa=self.spectral_abscissa,
                    best_response_gap=self.best_response_gap,
                    deviation_min_increase=self.deviation_min_increase,
                    deviation_trials=self.deviation_trials,
                    deviation_never_lower=self.deviation_never_lower, ok=self.ok)


def certify_nash(game: LQGame, solution, n_trials=50, seed=0, scales=(1e-3, 1e-2, 1e-1),
                 tol=1e-12):
    """Independent evidence that `solution` is a stabilising feedback Nash equilibrium.

    - residuals of the coupled AREs, within max(tol, the rounding floor at P);
    - stabilising: A_cl Hurwitz, with its spectral abscissa;
    - best-response gap: each P_i against the one-player CARE of player i's reply to the
      others' gains (a second, independent solver);
    - unilateral deviations: random perturbations dK of each player's gain, others
      frozen; the player's cost matrix X_i(K_i + dK) - P_i must be PSD (no e0 lowers
      its cost; an unstable deviation costs inf). The smallest eigenvalue seen is given.
    """
    P, K = list(solution.P), list(solution.K)
    F = game.residuals(P)
    Acl = game.closed_loop(K)
    sa = float(np.max(np.linalg.eigvals(Acl).real))
    gaps = []
    for i in range(game.N):
        try:
            X, _ = best_response(game, K, i)
            gaps.append(float(np.linalg.norm(X - P[i]) / max(np.linalg.norm(P[i]), 1e-300)))
        except (np.linalg.LinAlgError, ValueError):
            gaps.append(float("inf"))
    rng = np.random.default_rng(seed)
    lower_tol = 1e-9 * max(1.0, max(np.max(np.abs(p)) for p in P))
    mins, never_lower = [], True
    for i in range(game.N):
        worst = float("inf")
        for t in range(n_trials):
            dK = rng.standard_normal(K[i].shape)
            dK *= scales[t % len(scales)] * max(1.0, np.linalg.norm(K[i])) / np.linalg.norm(dK)
            Kd = list(K)
            Kd[i] = K[i] + dK
            X = cost_matrices(game, Kd)
            if X is None:
                continue
            lam = float(np.linalg.eigvalsh(X[i] - P[i])[0])
            worst = min(worst, lam)
        mins.append(worst)
        if worst < -lower_tol:
            never_lower = False
    tolerance, floor = accepted_tolerance(game, P, tol)
    return NashCertificate(
        residuals=[float(np.max(np.abs(f))) for f in F],
        relative_residual=game.relative_residual(P), residual_floor=floor,
        tolerance=tolerance, stabilising=sa < 0,
        spectral_abscissa=sa, best_response_gap=gaps, deviation_min_increase=mins,
        deviation_trials=n_trials, deviation_never_lower=never_lower)
