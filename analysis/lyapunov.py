"""Lyapunov equations of the game: policy evaluation, Lyapunov iterations, the team start.

Under fixed gains u_j = -K_j e, player i's cost matrix X_i (J_i = 1/2 e0' X_i e0) solves
A_cl' X_i + X_i A_cl + Q_i + sum_j K_j' R_ij K_j = 0 (spec section 3).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.linalg.lapack import dtrsyl

from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.solution import SolverAttemptError, spectral_abscissa


def lyapunov_solver(Acl):
    """(solve, stable): solve(Y) returns X with A_cl' X + X A_cl = Y.

    One real Schur form A_cl = U T U' serves every right side (Bartels-Stewart with
    LAPACK's trsyl on the quasi-triangular T); `stable` says whether A_cl is Hurwitz
    (the diagonal of the standardised real Schur form holds the real parts).
    """
    T, U = sla.schur(Acl, output="real", check_finite=False)

    def solve(Y):
        Xt, scale, info = dtrsyl(T, T, U.T @ Y @ U, trana="T")
        if info < 0:
            raise np.linalg.LinAlgError(f"trsyl failed (info={info})")
        return U @ (Xt / scale) @ U.T
    return solve, bool(np.max(np.diag(T)) < 0)


def policy_evaluation(game: LQGame, K):
    """Each player's cost matrix X_i under the gains K (Lyapunov equations), or None
    when A - sum_j B_j K_j is not Hurwitz."""
    solve, stable = lyapunov_solver(game.closed_loop(K))
    if not stable:
        return None
    X = []
    for i in range(game.N):
        W = game.Q[i] + sum(K[j].T @ game.R[i][j] @ K[j] for j in range(game.N))
        Xi = solve(-W)
        X.append(0.5 * (Xi + Xi.T))
    return X


def lyapunov_iterations(game: LQGame, P0, tol, max_iter, label):
    """Li-Gajic iterations P_i <- cost of player i under the gains of P; (P, iterations)."""
    P = P0
    res = game.relative_residual(P)
    for it in range(1, max_iter + 1):
        X = policy_evaluation(game, game.gains(P))
        if X is None:
            sa = spectral_abscissa(game.closed_loop(game.gains(P)))
            raise SolverAttemptError(f"{label}: iterate {it} is not stabilising "
                                     f"(spectral abscissa {sa:.4g})")
        P = X
        res = game.relative_residual(P)
        if not np.isfinite(res) or res > 1e12:
            raise SolverAttemptError(f"{label}: diverged at iteration {it}")
        if res <= tol:
            return P, it
    raise SolverAttemptError(f"{label}: ran out of iterations ({max_iter}), relative "
                             f"residual {res:.3g}")


def team_gains(game: LQGame, Q=None, R=None):
    """Drake's LQR gains of the team problem, split per player: (K_1, ..., K_N).

    All inputs at once, state weight Q (default: the PSD part of sum_i Q_i with a small
    floor, always well posed) and input weight R (default blkdiag(R_ii)).
    """
    from pydrake.systems.controllers import LinearQuadraticRegulator

    if Q is None:
        w, V = np.linalg.eigh(sum(game.Q))
        floor = 1e-3 * max(1.0, float(np.max(np.abs(w))))
        Q = (V * np.maximum(w, floor)) @ V.T
        Q = 0.5 * (Q + Q.T)             # exactly symmetric, as Drake's CARE checks (1e-10)
    if R is None:
        R = sla.block_diag(*[game.R[i][i] for i in range(game.N)])
    Kt, _ = LinearQuadraticRegulator(game.A, np.hstack(game.B), Q, R)
    cols = np.cumsum([0] + [B.shape[1] for B in game.B])
    return [Kt[cols[i]:cols[i + 1], :] for i in range(game.N)]


def team_start(game: LQGame, lyapunov_steps=3):
    """Stabilising start for Newton: each player's cost under the team LQR gains
    (`team_gains` with its defaults), improved by up to `lyapunov_steps` Lyapunov
    iterations while they lower the residual. None when the team gains do not stabilise.
    """
    X = policy_evaluation(game, team_gains(game))
    if X is None:
        return None
    res = game.relative_residual(X)
    for _ in range(lyapunov_steps):
        Xn = policy_evaluation(game, game.gains(X))
        rn = game.relative_residual(Xn) if Xn is not None else np.inf
        if not rn < res:
            break
        X, res = Xn, rn
    return X
