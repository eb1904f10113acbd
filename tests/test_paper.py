"""The paper's numbers verbatim, the documented choices, the project's games."""

import numpy as np
import pytest
import scipy.linalg as sla
from pydrake.multibody.plant import MultibodyPlant

from baxter_nash import analysis as an
from baxter_nash import models
from baxter_nash.analysis import games, paper
from baxter_nash.analysis.alpha_choice import choose_alpha
from arm_bounds import acceleration_budget


def test_paper_weights_verbatim():
    Q = paper.paper_Q()
    np.testing.assert_array_equal(np.diag(Q)[:7], [7, 9, 7, 10, 5, 8, 5])
    np.testing.assert_array_equal(Q[:7, 7:], 6 * np.eye(7))
    np.testing.assert_array_equal(Q[7:, 7:], 0.5 * np.diag([7, 9, 7, 10, 5, 8, 5]))
    L = paper.paper_L()
    np.testing.assert_array_equal(np.diag(L)[:7], [7, 9, 70, 15, 25, 80, 25])
    # Symmetric part of the printed blocks L12 = -6 I, L21 = 10 I.
    np.testing.assert_array_equal(L[:7, 7:], 2 * np.eye(7))
    np.testing.assert_array_equal(L, L.T)
    g = games.paper_game(quiet=True)
    np.testing.assert_array_equal(g.R[0][0], 10 * np.eye(7))
    np.testing.assert_array_equal(g.R[0][1], np.eye(7))
    np.testing.assert_array_equal(g.R[1][0], np.eye(7))
    np.testing.assert_array_equal(g.R[1][1], 7.5 * np.eye(7))


def test_paper_Q_is_indefinite_as_the_spec_says():
    lam = np.linalg.eigvalsh(paper.paper_Q())[0]
    # Per joint block [[q, 6], [6, q/2]]: smallest eigenvalue (3q/2 - sqrt(q^2/4 + 144))/2,
    # most negative at q = 5.
    q = 5.0
    assert lam == pytest.approx((1.5 * q - np.sqrt(q * q / 4 + 144)) / 2, rel=1e-12)
    assert lam == pytest.approx(-2.38, abs=0.005)
    with pytest.raises(an.GameSpecError, match=r"Q\[0\]: not positive semi-definite"):
        games.game_from_weights([paper.paper_Q(), paper.paper_L()],
                                  [[paper.R11, paper.R12], [paper.R21, paper.R22]])
    with pytest.warns(an.IndefiniteWeightWarning, match=r"Q\[0\] has smallest eigenvalue -2.37"):
        games.paper_game()


def test_default_game_is_psd_and_nearest_per_joint():
    Q = paper.default_Q()
    assert np.linalg.eigvalsh(Q)[0] == pytest.approx(paper.Q_FLOOR, rel=1e-9)
    P = paper.paper_Q()
    for k in range(7):
        idx = np.ix_([k, 7 + k], [k, 7 + k])
        w_paper = np.linalg.eigvalsh(P[idx])
        w_new = np.linalg.eigvalsh(Q[idx])
        np.testing.assert_allclose(w_new, np.maximum(w_paper, paper.Q_FLOOR), rtol=1e-12)
    # Joints whose blocks were PSD are untouched.
    for k in (1, 3):
        np.testing.assert_allclose(Q[np.ix_([k, 7 + k], [k, 7 + k])],
                                   P[np.ix_([k, 7 + k], [k, 7 + k])], rtol=1e-12)
    g = games.default_game()
    assert not g.indefinite
    assert an.certify_nash(g, an.solve_nash_care(g)).ok


def test_alpha_is_the_one_the_analysis_chooses():
    plant = MultibodyPlant(0.0)
    arm = models.add_arm_model(plant)
    plant.Finalize()
    budget = acceleration_budget(plant, arm, share=0.25)
    choice = choose_alpha(games.default_game, 0.05, budget)
    assert choice.alpha == paper.ALPHA
    by_alpha = {row[0]: row for row in choice.table}
    assert by_alpha[0.5][2] > 5.0 >= by_alpha[paper.ALPHA][2]
    assert all(row[3] < 1.0 for row in choice.table)
    # The settling claim by matrix exponentials, independently of the table's sampling:
    # from every joint 0.05 rad off at rest, |e1| stays under 1 % of that after 5 s for
    # the chosen alpha, and not for the next smaller one on the grid.
    def worst_after(alpha, t0=5.0):
        sol = an.solve_nash_care(games.default_game(alpha))
        e1 = -0.05 * np.ones(7)
        e0 = np.concatenate([e1, alpha * e1])
        return max(np.max(np.abs((sla.expm(sol.A_cl * t) @ e0)[:7]))
                   for t in np.linspace(t0, 3 * t0, 201))
    assert worst_after(paper.ALPHA) <= 0.01 * 0.05
    assert worst_after(0.5) > 0.01 * 0.05


def test_preset_lookup_errors():
    with pytest.raises(ValueError, match="preset: 'nope' is unknown"):
        games.preset_game("nope")
    with pytest.raises(ValueError, match="n_players"):
        games.preset_game("default", n_players=5)
