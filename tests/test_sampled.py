"""The sampled, delayed error system against closed forms (analysis.sampled)."""

import numpy as np
import pytest

from baxter_nash import analysis as an
from baxter_nash.analysis import games, sampled


def pd_double_integrator(kp, kd):
    """e = [e1; e1'], e'' = w, w = -kp e1 - kd e1' (one joint under a PD)."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    return A, B, np.array([[kp, kd]])


def continuous_delay_margin(kp, kd):
    """tau* of s^2 + (kd s + kp) exp(-s tau) = 0: the crossover w with w^2 = |kp + j kd w|,
    where the phase of kp + j kd w equals w tau."""
    w = np.sqrt((kd**2 + np.sqrt(kd**4 + 4 * kp**2)) / 2)
    return np.arctan2(kd * w, kp) / w


def test_zoh_discretisation_of_a_double_integrator():
    A, B, _ = pd_double_integrator(1.0, 1.0)
    h = 0.013
    Phi, Gamma = sampled.zoh_discretisation(A, B, h)
    np.testing.assert_allclose(Phi, [[1.0, h], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(Gamma, [[h * h / 2], [h]], atol=1e-15)


def test_delayed_loop_is_the_recursion_it_describes():
    A, B, K = pd_double_integrator(3.0, 2.0)
    h, m = 0.01, 4
    F = sampled.sampled_delayed_loop(A, B, K, h, m).toarray()
    Phi, Gamma = sampled.zoh_discretisation(A, B, h)
    rng = np.random.default_rng(1)
    e, queue = rng.standard_normal(2), list(rng.standard_normal(m))
    z = np.concatenate([e, queue])
    for _ in range(25):
        w = -(K @ e)[0]
        e = Phi @ e + Gamma[:, 0] * queue.pop(0)
        queue.append(w)
        z = F @ z
        np.testing.assert_allclose(z, np.concatenate([e, queue]), atol=1e-12)


@pytest.mark.parametrize("kp, kd", [(1.7, 1.7), (4.1, 3.6), (25.0, 10.0)])
def test_largest_stable_delay_tends_to_the_continuous_margin(kp, kd):
    A, B, K = pd_double_integrator(kp, kd)
    tau = continuous_delay_margin(kp, kd)
    h = tau / 250
    m, rho, rho_next = sampled.largest_stable_delay(A, B, K, h)
    assert rho < 1.0 <= rho_next
    # The hold adds half a period on average: m h + h/2 is the equivalent delay.
    assert (m + 0.5) * h == pytest.approx(tau, rel=5e-3)


def test_paper_game_decouples_by_joint_and_its_margin_is_the_weakest_joints():
    g = games.paper_game(quiet=True)
    K = sum(an.solve_nash_care(g).K)
    parts = sampled.decoupled_parts(g.A, g.B[0], K)
    assert sorted(len(s) for s, _ in parts) == [2] * 7
    kp = np.diag(K[:, :7]) + np.diag(K[:, 7:]) * 1.0
    kd = np.diag(K[:, 7:])
    h = 0.01
    m, _, _ = sampled.largest_stable_delay(g.A, g.B[0], K, h)
    each = [sampled.largest_stable_delay(*pd_double_integrator(a, b), h)[0]
            for a, b in zip(kp, kd)]
    assert m == min(each)
    assert (m + 0.5) * h == pytest.approx(min(continuous_delay_margin(kp, kd)), rel=0.03)
