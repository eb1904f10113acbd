"""Games that split into independent subgames (analysis.subgames) against the whole
game's Newton solve and against Drake's LQR of every player's best response."""

import numpy as np
import pytest
import scipy.linalg as sla
from pydrake.systems.controllers import LinearQuadraticRegulator

from baxter_nash import analysis as an
from baxter_nash import models
from baxter_nash.analysis import bench, games
from baxter_nash.analysis.subgames import split


def best_responses_hold(game, sol, tol=1e-8):
    """Each P_i is Drake's LQR of player i against the others' gains."""
    for i in range(game.N):
        others = [j for j in range(game.N) if j != i]
        Ai = game.A - sum(game.B[j] @ sol.K[j] for j in others)
        Qi = game.Q[i] + sum(sol.K[j].T @ game.R[i][j] @ sol.K[j] for j in others)
        _, S = LinearQuadraticRegulator(Ai, game.B[i], 0.5 * (Qi + Qi.T), game.R[i][i])
        np.testing.assert_allclose(sol.P[i], S, rtol=tol, atol=tol * np.abs(S).max())


def permuted_block_game(seed, blocks, size, players, inputs=1):
    """A game of `blocks` random independent subgames of `size` states, its states and
    inputs shuffled; returns the game and each subgame's state indices."""
    rng = np.random.default_rng(seed)
    n, m = blocks * size, blocks * inputs
    diag = lambda make: sla.block_diag(*[make() for _ in range(blocks)])
    A = diag(lambda: rng.standard_normal((size, size)))
    B = [diag(lambda: rng.standard_normal((size, inputs))) for _ in range(players)]

    def psd():
        G = rng.standard_normal((size, size))
        return G @ G.T / size + 0.1 * np.eye(size)
    Q = [diag(psd) for _ in range(players)]
    R = [[diag(lambda own=(i == j): (2.0 if own else 0.3 * rng.random()) * np.eye(inputs))
          for j in range(players)] for i in range(players)]
    p = rng.permutation(n)
    u = [rng.permutation(m) for _ in range(players)]
    game = an.LQGame(A[np.ix_(p, p)], [B[i][np.ix_(p, u[i])] for i in range(players)],
                     [q[np.ix_(p, p)] for q in Q],
                     [[R[i][j][np.ix_(u[j], u[j])] for j in range(players)]
                      for i in range(players)])
    where = np.argsort(p)
    return game, [np.sort(where[b * size:(b + 1) * size]) for b in range(blocks)]


def test_the_paper_game_splits_per_joint():
    g = games.paper_game(quiet=True)
    parts = split(g)
    joints = len(models.BAXTER.joint_names)
    assert parts.count == joints
    for c in range(joints):                    # e_q and e_v of joint c, torque c of each
        assert parts.states[c].tolist() == [c, joints + c]
        assert [parts.inputs[i][c].tolist() for i in range(2)] == [[c], [c]]


@pytest.mark.parametrize("name", ["paper", "three_players", "tiled_28_joints"])
def test_the_split_solve_is_the_whole_games_solve(name):
    g = {"paper": lambda: games.paper_game(quiet=True),
         "three_players": lambda: games.three_player_game(models.BAXTER.q3),
         "tiled_28_joints": lambda: bench.scaled_game(28, 2)}[name]()
    fast = an.solve_nash_care(g)
    assert "independent subgames" in fast.attempts[-1]
    whole = an.solve_nash_care(g, method="newton")
    for p, q in zip(fast.P, whole.P):
        np.testing.assert_allclose(p, q, rtol=1e-10, atol=1e-10 * np.abs(q).max())
    assert fast.residual <= 1e-12 and fast.spectral_abscissa < 0
    best_responses_hold(g, fast)


@pytest.mark.parametrize("seed", range(8))
def test_shuffled_block_games_are_found_and_solved(seed):
    size, players = 2 + seed % 3, 2 + seed % 2
    g, blocks = permuted_block_game(seed, 4, size, players, inputs=1 + seed % 2)
    parts = split(g)
    assert parts is not None and parts.count == 4
    assert sorted(map(tuple, parts.states.tolist())) == sorted(map(tuple, blocks))
    fast = an.solve_nash_care(g)
    assert "independent subgames" in fast.attempts[-1]
    assert fast.residual <= 1e-12 and fast.spectral_abscissa < 0
    best_responses_hold(g, fast)
    whole = an.solve_nash_care(g, method="newton")
    for p, q in zip(fast.P, whole.P):
        np.testing.assert_allclose(p, q, rtol=1e-8, atol=1e-8 * np.abs(q).max())


def test_a_game_that_does_not_split_is_solved_whole():
    g = games.paper_game(quiet=True)
    with pytest.warns(UserWarning, match="indefinite"):       # the paper's Q is
        coupled = an.LQGame(g.A, g.B, [q + 0.01 * np.ones_like(q) for q in g.Q], g.R,
                            allow_indefinite=True)
    assert split(coupled) is None
    sol = an.solve_nash_care(coupled)
    assert sol.attempts[-1].startswith("newton from team start")
    best_responses_hold(coupled, sol)


def test_subgames_of_unequal_sizes_are_solved_whole():
    g2, _ = permuted_block_game(1, 2, 2, 2)
    g3, _ = permuted_block_game(2, 1, 3, 2)
    both = an.LQGame(sla.block_diag(g2.A, g3.A),
                     [sla.block_diag(b2, b3) for b2, b3 in zip(g2.B, g3.B)],
                     [sla.block_diag(q2, q3) for q2, q3 in zip(g2.Q, g3.Q)],
                     [[sla.block_diag(g2.R[i][j], g3.R[i][j]) for j in range(2)]
                      for i in range(2)])
    assert split(both) is None
    best_responses_hold(both, an.solve_nash_care(both))
