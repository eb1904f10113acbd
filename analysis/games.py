"""The project's games: the paper's as printed, the PSD default, a third player, and the
integral-augmented and team variants, all on the tracking-error system (10)-(12)."""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla

from baxter_nash.analysis import paper
from baxter_nash.analysis.error_system import error_system, integral_error_system
from baxter_nash.analysis.lq_game import IndefiniteWeightWarning, LQGame

PRESETS = ("paper", "default")


def game_from_weights(Qs, R, alpha=paper.ALPHA, allow_indefinite=False):
    """The tracking game of eqs. (10)-(14) with every player acting through B = [0; I],
    on as many joints as the weights have (Q_i is 2n x 2n)."""
    A, B = error_system(alpha, np.asarray(Qs[0]).shape[0] // 2)
    return LQGame(A, [B] * len(Qs), Qs, R, allow_indefinite=allow_indefinite)


def paper_game(alpha=paper.ALPHA, quiet=False):
    """The paper's two-player game, its indefinite Q accepted (allow_indefinite=True)."""
    with warnings.catch_warnings():
        if quiet:
            warnings.simplefilter("ignore", IndefiniteWeightWarning)
        return game_from_weights([paper.paper_Q(), paper.paper_L()], paper.paper_R(), alpha,
                                 allow_indefinite=True)


def default_game(alpha=paper.ALPHA, q11=None, l11=None):
    """PSD two-player game closest to the paper's intent: the paper's block form (15) on
    per-joint weights q11 and l11 (the paper's Q11 and L11 by default), each joint's Q
    block floored (paper.floor_joint_blocks)."""
    Q, L = paper.block_weights(q11, l11)
    n = Q.shape[0] // 2
    Q = paper.floor_joint_blocks(Q, paper.Q_FLOOR, n)
    return game_from_weights([Q, L], paper.scalar_R(n), alpha)


def three_player_game(q3, alpha=paper.ALPHA, q11=None, l11=None):
    """An N = 3 extension: the default game plus a third player weighting e1 by the
    per-joint weights q3 (and e2 by 0.5), acting through the same input."""
    Q, L = paper.block_weights(q11, l11)
    n = Q.shape[0] // 2
    Q3 = np.block([[np.diag(np.asarray(q3, dtype=float)), np.zeros((n, n))],
                   [np.zeros((n, n)), 0.5 * np.eye(n)]])
    I = np.eye(n)
    (r11, r12), (r21, r22) = paper.scalar_R(n)
    R = [[r11, r12, 0.5 * I], [r21, r22, 0.5 * I], [0.5 * I, 0.5 * I, 5.0 * I]]
    return game_from_weights([paper.floor_joint_blocks(Q, paper.Q_FLOOR, n), L, Q3], R, alpha)


def preset_game(name, alpha=paper.ALPHA, n_players=2, q11=None, l11=None, q3=None):
    """A game by preset name: "paper" (verbatim, Baxter's seven joints only) or "default"
    on per-joint weights q11, l11 (the paper's by default); n_players 3 extends the
    default with a third player weighting e1 by q3."""
    if name not in PRESETS:
        raise ValueError(f"preset: {name!r} is unknown; choose one of {', '.join(PRESETS)}")
    if n_players == 3:
        if name != "default":
            raise ValueError("n_players: 3 players exist only for the 'default' preset")
        if q3 is None:
            raise ValueError("q3: the third player's per-joint weights are needed for 3 players")
        return three_player_game(q3, alpha, q11, l11)
    if n_players != 2:
        raise ValueError(f"n_players: {n_players} is not offered by the presets (2 or 3)")
    if name == "paper":
        return paper_game(alpha, quiet=True)
    return default_game(alpha, q11, l11)


def integral_game(game: LQGame, integral_weights, alpha, r_scale=1.0):
    """`game` on the error system augmented with z = integral of e1 (state [z; e1; e2]).

    integral_weights: per player, the weight w_i (scalar or per-joint vector) of z in
    player i's cost, Q_i^z = blkdiag(diag(w_i), Q_i); r_scale (scalar or per joint s) makes every R_ij diag(s)^1/2 R_ij diag(s)^1/2.
    """
    n = game.n // 2
    A, B = integral_error_system(alpha, n)
    Qs = [sla.block_diag(np.diag(np.broadcast_to(np.asarray(w, dtype=float), (n,))), Q)
          for w, Q in zip(integral_weights, game.Q)]
    scale = np.diag(np.sqrt(np.broadcast_to(np.asarray(r_scale, dtype=float), (n,))))
    R = [[scale @ r @ scale for r in row] for row in game.R]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IndefiniteWeightWarning)
        return LQGame(A, [B] * game.N, Qs, R, allow_indefinite=game.allow_indefinite)


def team_weights(game: LQGame):
    """(Q, R) of the cooperative problem min J_1 + ... + J_N over all inputs at once:
    Q = sum_i Q_i and R = blkdiag(sum_i R_ij over j's input)."""
    Q = sum(game.Q)
    R = sla.block_diag(*[sum(game.R[i][j] for i in range(game.N)) for j in range(game.N)])
    return 0.5 * (Q + Q.T), R
