"""Timing helpers and scalable games for scripts/bench_riccati.py."""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla

from baxter_nash.analysis import games
from baxter_nash.analysis import paper
from baxter_nash.analysis.coupled_riccati import solve_nash_care


def scaled_game(n_joints, n_players, alpha=paper.ALPHA):
    """The default game's weights tiled over n_joints joints, for n_players players.

    Players beyond the second weight e1 like player 1 with a third of its weight and
    pay 0.5 I on each other player's input and 5 I on their own.
    """
    reps = -(-n_joints // paper.N_JOINTS)
    tile = lambda M7: np.kron(np.eye(reps), M7)[:n_joints, :n_joints]
    def big(Q14):
        blocks = [[tile(Q14[:7, :7]), tile(Q14[:7, 7:])], [tile(Q14[7:, :7]), tile(Q14[7:, 7:])]]
        return np.block(blocks)
    Qs = [big(paper.default_Q()), big(paper.paper_L())]
    I = np.eye(n_joints)
    R = [[10 * I, I], [I, 7.5 * I]]
    for k in range(2, n_players):
        Qs.append(big(paper.default_Q()) / 3.0)
        for row in R:
            row.append(0.5 * I)
        R.append([0.5 * I] * k + [5.0 * I])
    return games.game_from_weights(Qs[:n_players], [r[:n_players] for r in R[:n_players]],
                                     alpha)


def lqr_reference(game):
    """Drake's LQR on the same A with the stacked B, Q_1 and block-diagonal R_ii."""
    from pydrake.systems.controllers import LinearQuadraticRegulator

    Ball = np.hstack(game.B)
    Rt = sla.block_diag(*[game.R[i][i] for i in range(game.N)])
    return lambda: LinearQuadraticRegulator(game.A, Ball, game.Q[0], Rt)


def interleaved_medians(fns, repeats=30, warmup=2):
    """Median time of each callable, calls interleaved so machine noise hits all alike."""
    for fn in fns:
        for _ in range(warmup):
            fn()
    ts = [[] for _ in fns]
    for _ in range(repeats):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            ts[k].append(time.perf_counter() - t0)
    return [float(np.median(t)) for t in ts]


def bench_row(game, repeats=30, method="auto"):
    sol = solve_nash_care(game, method=method)
    t_nash, t_lqr = interleaved_medians(
        [lambda: solve_nash_care(game, method=method), lqr_reference(game)], repeats)
    return dict(n=game.n, N=game.N, method=method, nash_ms=1e3 * t_nash, lqr_ms=1e3 * t_lqr,
                ratio=t_nash / t_lqr, residual=sol.residual, iterations=sol.iterations)
