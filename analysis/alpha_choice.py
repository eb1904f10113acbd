"""The choice of alpha (eq. (3)) that the paper leaves open: tracking speed against effort."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from baxter_nash.analysis.coupled_riccati import solve_nash_care
from baxter_nash.analysis.error_system import alpha_matrix


SETTLE_TIME_S = 5.0     # the design settles the paper's initial error within this (s)


@dataclass
class AlphaChoice:
    alpha: float
    table: list      # rows (alpha, convergence rate, settling time, peak correction / budget)


def sampled_response(A, x0, t_end, n_samples):
    """Sample times on [0, t_end] and x(t) = expm(A t) x0 at them (one expm, stepped)."""
    ts = np.linspace(0.0, t_end, n_samples)
    Phi = sla.expm(A * (ts[1] - ts[0]))
    X = np.empty((n_samples, len(x0)))
    X[0] = x0
    for k in range(1, n_samples):
        X[k] = Phi @ X[k - 1]
    return ts, X


def settling_time(ts, e1, tolerance):
    """The time after which every |e1_k| stays within tolerance (inf: not by the end)."""
    outside = np.nonzero(np.max(np.abs(e1), axis=1) > tolerance)[0]
    if not outside.size:
        return 0.0
    return float("inf") if outside[-1] + 1 >= len(ts) else float(ts[outside[-1] + 1])


def error_response(sol, e0, t_end, n_samples=3001):
    """Sample times, e(t) = expm(A_cl t) e0 and sum_i u_i(t) = -sum_i K_i e(t)."""
    ts, E = sampled_response(sol.A_cl, e0, t_end, n_samples)
    return ts, E, -E @ sum(sol.K).T


def choose_alpha(make_game, e1_max, accel_budget, settle_time=SETTLE_TIME_S, settle_fraction=0.01,
                 grid=(0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)):
    """The gentlest alpha that settles the paper's worst initial error in time, in budget.

    For each alpha on the grid: solve the game (`make_game(alpha)`), start from the
    worst initial error of the paper's experiment (every joint off by e1_max, at rest,
    so e1' = 0 and e2 = alpha e1), and measure (a) the settling time, after which every
    |e1_k(t)| stays below settle_fraction * e1_max, and (b) the peak correction
    acceleration |sum_i u_i| per joint against accel_budget (rad/s^2 per joint: a share
    of each joint's effort limit over the largest mass-matrix row sum). The smallest
    alpha that settles within settle_time and stays within budget is chosen: larger
    alpha settles only slightly faster while its correction grows about linearly.
    """
    budget = np.asarray(accel_budget, dtype=float)
    rows, chosen = [], None
    for a in grid:
        game = make_game(float(a))
        sol = solve_nash_care(game)
        n = game.n // 2
        e1 = -e1_max * np.ones(n)
        e0 = np.concatenate([e1, alpha_matrix(a, n) @ e1])
        ts, E, U = error_response(sol, e0, t_end=3.0 * settle_time)
        t_settle = settling_time(ts, E[:, :n], settle_fraction * e1_max)
        ratio = float(np.max(np.max(np.abs(U), axis=0) / budget))
        rows.append((float(a), -sol.spectral_abscissa, t_settle, ratio))
        if chosen is None and t_settle <= settle_time and ratio <= 1.0:
            chosen = float(a)
    if chosen is None:
        raise ValueError("accel_budget: no alpha on the grid settles within settle_time "
                         "inside the budget; widen the grid, the budget or settle_time")
    return AlphaChoice(chosen, rows)
