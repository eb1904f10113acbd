"""Games of the project: the paper's as printed (spec section 4) and a PSD default.

Every choice the paper leaves open is made here, explicitly, and `paper_departures`
reports each one in plain words, with the numbers measured from the matrices.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .error_system import alpha_matrix, error_system
from .lq_game import IndefiniteWeightWarning, LQGame

N_JOINTS = 7
JOINT_NAMES = ("S0", "S1", "E0", "E1", "W0", "W1", "W2")

# Spec section 4, verbatim.
Q11 = np.diag([7.0, 9.0, 7.0, 10.0, 5.0, 8.0, 5.0])
Q12 = 6.0 * np.eye(N_JOINTS)
Q22 = 0.5 * Q11
L11 = np.diag([7.0, 9.0, 70.0, 15.0, 25.0, 80.0, 25.0])
L12_PRINTED = -6.0 * np.eye(N_JOINTS)
L21_PRINTED = 10.0 * np.eye(N_JOINTS)
R11 = 10.0 * np.eye(N_JOINTS)
R12 = 1.0 * np.eye(N_JOINTS)
R21 = 1.0 * np.eye(N_JOINTS)
R22 = 7.5 * np.eye(N_JOINTS)

# The paper's open choices, made here:
# L12: e'Le only sees the symmetric part of L, so the printed L12 = -6I and L21 = 10I
#   enter the cost as their average, (L12 + L21')/2 = 2I.
L12 = 0.5 * (L12_PRINTED + L21_PRINTED.T)
# L22: not given; by analogy with Q22 = 0.5 Q11.
L22 = 0.5 * L11
# alpha: not given; chosen by `choose_alpha` for the default game (tracking speed
# against the arm's effort limits, see tests/test_presets.py which re-derives it).
ALPHA = 1.0
# The default game's Q: the paper's Q with each joint's 2x2 block [[Q11_k, 6],
# [6, 0.5 Q11_k]] replaced by its nearest matrix (Frobenius norm) whose eigenvalues
# are at least Q_FLOOR, i.e. its eigenvalues clipped from below.
Q_FLOOR = 0.1

PRESETS = ("paper", "default")


def paper_Q():
    return np.block([[Q11, Q12], [Q12.T, Q22]])


def paper_L():
    return np.block([[L11, L12], [L12.T, L22]])


def _floor_joint_blocks(Q, floor, n=N_JOINTS):
    out = np.array(Q, dtype=float)
    for k in range(n):
        idx = [k, n + k]
        w, V = np.linalg.eigh(Q[np.ix_(idx, idx)])
        out[np.ix_(idx, idx)] = (V * np.maximum(w, floor)) @ V.T
    return out


def default_Q():
    return _floor_joint_blocks(paper_Q(), Q_FLOOR)


def _R():
    return [[R11, R12], [R21, R22]]


def game_from_weights(Qs, R, alpha=ALPHA, allow_indefinite=False, n_joints=N_JOINTS):
    """The tracking game of eqs. (10)-(14) with every player acting through B = [0; I]."""
    A, B = error_system(alpha, n_joints)
    return LQGame(A, [B] * len(Qs), Qs, R, allow_indefinite=allow_indefinite)


def paper_game(alpha=ALPHA, quiet=False):
    """The paper's two-player game, its indefinite Q accepted (allow_indefinite=True)."""
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore", IndefiniteWeightWarning)
        return game_from_weights([paper_Q(), paper_L()], _R(), alpha, allow_indefinite=True)


def default_game(alpha=ALPHA):
    """PSD two-player game closest to the paper's intent (Q joint blocks floored)."""
    return game_from_weights([default_Q(), paper_L()], _R(), alpha)


def three_player_game(alpha=ALPHA):
    """An N = 3 extension: the default game plus a third player weighting e1 only."""
    Q3 = np.block([[np.diag([20.0, 20, 20, 20, 10, 10, 10]), np.zeros((7, 7))],
                   [np.zeros((7, 7)), 0.5 * np.eye(7)]])
    I = np.eye(N_JOINTS)
    R = [[R11, R12, 0.5 * I], [R21, R22, 0.5 * I], [0.5 * I, 0.5 * I, 5.0 * I]]
    return game_from_weights([default_Q(), paper_L(), Q3], R, alpha)


def preset_game(name, alpha=ALPHA, n_players=2):
    """A game by preset name ("paper" or "default"); n_players 3 extends the default."""
    if name not in PRESETS:
        raise ValueError(f"preset: {name!r} is unknown; choose one of {', '.join(PRESETS)}")
    if n_players == 3:
        if name != "default":
            raise ValueError("n_players: 3 players exist only for the 'default' preset")
        return three_player_game(alpha)
    if n_players != 2:
        raise ValueError(f"n_players: {n_players} is not offered by the presets (2 or 3)")
    return paper_game(alpha, quiet=True) if name == "paper" else default_game(alpha)


@dataclass
class AlphaChoice:
    alpha: float
    table: list      # rows (alpha, convergence rate, settling time, peak correction / budget)


def error_response(sol, e0, t_end, n_samples=3001):
    """Sample times, e(t) = expm(A_cl t) e0 and sum_i u_i(t) = -sum_i K_i e(t)."""
    ts = np.linspace(0.0, t_end, n_samples)
    Phi = sla.expm(sol.A_cl * (ts[1] - ts[0]))
    E = np.empty((n_samples, len(e0)))
    E[0] = e0
    for k in range(1, n_samples):
        E[k] = Phi @ E[k - 1]
    return ts, E, -E @ sum(sol.K).T


def choose_alpha(make_game, e1_max, accel_budget, settle_time=5.0, settle_fraction=0.01,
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
    from .coupled_riccati import solve_nash_care

    budget = np.asarray(accel_budget, dtype=float)
    rows, chosen = [], None
    for a in grid:
        game = make_game(float(a))
        sol = solve_nash_care(game)
        n = game.n // 2
        e1 = -e1_max * np.ones(n)
        e0 = np.concatenate([e1, alpha_matrix(a, n) @ e1])
        ts, E, U = error_response(sol, e0, t_end=3.0 * settle_time)
        outside = np.nonzero(np.max(np.abs(E[:, :n]), axis=1) > settle_fraction * e1_max)[0]
        t_settle = float(ts[outside[-1] + 1]) if outside.size and outside[-1] + 1 < len(ts) \
            else (0.0 if not outside.size else float("inf"))
        ratio = float(np.max(np.max(np.abs(U), axis=0) / budget))
        rows.append((float(a), -sol.spectral_abscissa, t_settle, ratio))
        if chosen is None and t_settle <= settle_time and ratio <= 1.0:
            chosen = float(a)
    if chosen is None:
        raise ValueError("accel_budget: no alpha on the grid settles within settle_time "
                         "inside the budget; widen the grid, the budget or settle_time")
    return AlphaChoice(chosen, rows)


def paper_departures(alpha=ALPHA, solution=None):
    """Plain-words report of every departure from, and unmet claim of, the paper.

    solution: the paper game's NashSolution at this alpha, if already solved.
    """
    from .coupled_riccati import solve_nash_care

    Q, L = paper_Q(), paper_L()
    qmin = float(np.linalg.eigvalsh(Q)[0])
    bad = [JOINT_NAMES[k] for k in range(N_JOINTS)
           if np.linalg.eigvalsh(np.array([[Q11[k, k], 6.0], [6.0, 0.5 * Q11[k, k]]]))[0] < 0]
    sol = solution or solve_nash_care(paper_game(alpha, quiet=True))
    p_eigs = [float(np.linalg.eigvalsh(p)[0]) for p in sol.P]
    lines = [
        "Hamiltonians (18)-(19) drop the 1/2 on the control terms; the gains (24)-(25) and "
        "this software use the 1/2 convention throughout.",
        f"Q is claimed positive semi-definite but is indefinite: smallest eigenvalue "
        f"{qmin:.4f}; the joint blocks [[Q11_k, 6], [6, 0.5 Q11_k]] of "
        f"{', '.join(bad)} are indefinite (Q11_k < sqrt(72) = {np.sqrt(72):.3f}). The "
        "paper preset keeps Q verbatim (allow_indefinite=True); the default preset clips "
        f"each joint block's eigenvalues at {Q_FLOOR}.",
        "L is claimed symmetric but L12 = -6 I and L21 = 10 I are not transposes: only the "
        "symmetric part of L enters e'Le, so L12 = L21' = (L12 + L21')/2 = 2 I is used.",
        "L22 is not given: L22 = 0.5 L11 is used, by analogy with Q22 = 0.5 Q11 "
        f"(L is then positive definite, smallest eigenvalue {np.linalg.eigvalsh(L)[0]:.4f}).",
        f"alpha is not given: alpha = {alpha} I, chosen by analysis.presets.choose_alpha "
        "for the default game: the gentlest alpha that settles the paper's worst initial "
        "error (0.05 rad on every joint) to 1 % within 5 s, with a correction inside a "
        "quarter of the effort limits.",
        "The desired trajectory is only described: a pick-and-place over an obstacle is "
        "planned with Drake's InverseKinematics (diagrams/trajectory).",
        "(4) writes G for the gravity vector phi(q) of (1).",
        f"With Q indefinite the players' value matrices need not be PSD: smallest "
        f"eigenvalues of P_1, P_2 are {p_eigs[0]:.4g}, {p_eigs[1]:.4g}"
        + (" (player 1's optimal cost is negative for some initial errors)."
           if p_eigs[0] < 0 else "."),
        f"The stabilising Nash solution exists (spectral abscissa "
        f"{sol.spectral_abscissa:.4f}), so the paper's stability claim holds for these "
        "choices.",
    ]
    return lines
