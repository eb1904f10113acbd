"""The cooperative (Pareto) baseline: one designer minimising J_1 + ... + J_N with all
inputs at once, by Drake's LinearQuadraticRegulator on the same error system."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baxter_nash.analysis.games import team_weights
from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.lyapunov import policy_evaluation
from baxter_nash.analysis.solution import ConstantGains


@dataclass
class TeamSolution(ConstantGains):
    """The team's gains split per player, and each player's cost matrix X_i under them
    (J_i = 1/2 e0' X_i e0); the same interface as the Nash solutions."""

    K: list
    P: list            # each player's cost matrix under the team gains
    A_cl: np.ndarray
    value: np.ndarray  # the team problem's Riccati solution: J_1 + ... + J_N = 1/2 e0' S e0


def solve_team(game: LQGame):
    """The team LQR of `game` (analysis.games.team_weights) and its players' costs."""
    from pydrake.systems.controllers import LinearQuadraticRegulator

    Q, R = team_weights(game)
    w, V = np.linalg.eigh(Q)
    if w[0] < -1e-9 * max(1.0, abs(w[-1])):
        raise ValueError(f"team state weight sum_i Q_i is indefinite (smallest eigenvalue "
                         f"{w[0]:.4g}); the cooperative problem has no LQR solution")
    Q = (V * np.maximum(w, 0.0)) @ V.T
    Q = 0.5 * (Q + Q.T)                 # exactly symmetric, as Drake's CARE checks (1e-10)
    K_all, S = LinearQuadraticRegulator(game.A, np.hstack(game.B), Q, R)
    cols = np.cumsum([0] + [B.shape[1] for B in game.B])
    K = [K_all[cols[i]:cols[i + 1], :] for i in range(game.N)]
    X = policy_evaluation(game, K)
    return TeamSolution(K=K, P=X, A_cl=game.closed_loop(K), value=0.5 * (S + S.T))

