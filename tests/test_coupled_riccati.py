"""The coupled-Riccati solvers against closed forms and second methods (spec section 3)."""

import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq
from pydrake.systems.controllers import LinearQuadraticRegulator

from baxter_nash import analysis as an
from baxter_nash import models
from baxter_nash.analysis import games


def scalar_game(a, q1, q2, r11, r22, r12, r21, **kw):
    return an.LQGame([[a]], [[[1.0]], [[1.0]]], [[[q1]], [[q2]]],
                     [[[[r11]], [[r12]]], [[[r21]], [[r22]]]], **kw)


# A scalar game with three stabilising Nash equilibria (found by search, verified below).
THREE = (1.976830678027123, 1.7258882014266685, 1.3038197142745254, 2.2036849027076673,
         1.4801036005687542, 0.4476304381479018, 0.2623353524090659)


def scalar_equilibria_by_scan(a, q1, q2, r11, r22, r12, r21):
    """Independent reference: for each p1, solve F2 = 0 for p2 (both branches), then
    find the sign changes of F1 along p1 and refine with brentq. Stabilising ones only."""
    s1, s2, s12, s21 = 1 / r11, 1 / r22, r12 / r22**2, r21 / r11**2

    def branches(p1):
        # F2 = -s2 p2^2 + (2a - 2 s1 p1) p2 + s21 p1^2 + q2
        A2, B2, C2 = -s2, 2 * a - 2 * s1 * p1, s21 * p1**2 + q2
        disc = B2**2 - 4 * A2 * C2
        if disc < 0:
            return [np.nan, np.nan]
        return [(-B2 + sg * np.sqrt(disc)) / (2 * A2) for sg in (1, -1)]

    def F1(p1, k):
        p2 = branches(p1)[k]
        return 2 * a * p1 - s1 * p1**2 - 2 * s2 * p1 * p2 + s12 * p2**2 + q1

    out = []
    grid = np.linspace(-50, 50, 200001)
    for k in range(2):
        vals = np.array([F1(p, k) for p in grid])
        for i in np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)[0]:
            p1 = brentq(F1, grid[i], grid[i + 1], args=(k,), xtol=1e-14)
            p2 = branches(p1)[k]
            if a - s1 * p1 - s2 * p2 < 0:
                out.append((p1, p2))
    return sorted(out)


def test_scalar_symmetric_game_closed_form():
    a, q, r, rc = 0.7, 2.0, 1.5, 0.4
    g = scalar_game(a, q, q, r, r, rc, rc)
    c = 3 / r - rc / r**2
    p = (a + np.sqrt(a * a + c * q)) / c
    for method in ("auto", "newton", "lyapunov", "dre"):
        sol = an.solve_nash_care(g, method=method)
        assert sol.P[0][0, 0] == pytest.approx(p, rel=1e-12), method
        assert sol.P[1][0, 0] == pytest.approx(p, rel=1e-12), method
        assert sol.K[0][0, 0] == pytest.approx(p / r, rel=1e-12)
        assert sol.residual <= 1e-12 and sol.A_cl[0, 0] < 0


def test_scalar_finite_horizon_closed_form():
    a, q, r, rc, T = 0.7, 2.0, 1.5, 0.4, 3.0
    g = scalar_game(a, q, q, r, r, rc, rc)
    c = 3 / r - rc / r**2
    beta = np.sqrt(a * a + c * q)
    sol = an.solve_nash_dre(g, T)
    for t in np.linspace(0, T, 13):
        tau = T - t
        p = q * np.sinh(beta * tau) / (beta * np.cosh(beta * tau) - a * np.sinh(beta * tau))
        assert sol.P_at(t)[0][0, 0] == pytest.approx(p, rel=1e-9, abs=1e-14)
        assert sol.P_at(t)[1][0, 0] == pytest.approx(p, rel=1e-9, abs=1e-14)
        assert sol.K_at(t)[0][0, 0] == pytest.approx(p / r, rel=1e-9, abs=1e-14)
    assert sol.times[0] == pytest.approx(0.0) and sol.times[-1] == pytest.approx(T)


def test_scalar_game_with_three_equilibria_exact_and_by_scan():
    g = scalar_game(*THREE)
    found = an.find_equilibria(g)
    ref = scalar_equilibria_by_scan(*THREE)
    assert len(ref) == 3
    got = sorted((s.P[0][0, 0], s.P[1][0, 0]) for s in found)
    np.testing.assert_allclose(got, ref, rtol=1e-9)
    for s in found:
        assert s.method == "exact" and s.spectral_abscissa < 0
        assert an.certify_nash(g, s).ok
    # Each can be continued from; "auto" returns one of them.
    for s in found:
        again = an.solve_nash_care(g, initial=s)
        assert again.P[0][0, 0] == pytest.approx(s.P[0][0, 0], rel=1e-10)
    auto = an.solve_nash_care(g)
    assert any(abs(auto.P[0][0, 0] - p1) < 1e-9 for p1, _ in ref)


def test_never_returns_a_non_stabilising_solution():
    g = scalar_game(*THREE)
    from baxter_nash.analysis.equilibria import _scalar_two_player_candidates
    s1, s2 = 1 / THREE[3], 1 / THREE[4]
    bad = [(p1, p2) for p1, p2 in _scalar_two_player_candidates(g)
           if THREE[0] - s1 * p1 - s2 * p2 > 0]
    assert bad, "this game has real non-stabilising solutions"
    p1, p2 = bad[0]
    with pytest.raises(an.NashSolveError, match="non-stabilising solution .spectral abscissa"):
        an.solve_nash_care(g, method="newton", initial=[[[p1]], [[p2]]])


def test_one_player_game_is_lqr_against_drake():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((5, 5))
    B = rng.standard_normal((5, 2))
    G = rng.standard_normal((5, 5))
    Q = G @ G.T + np.eye(5)
    R = np.diag([2.0, 0.5])
    K_ref, S_ref = LinearQuadraticRegulator(A, B, Q, R)
    sol = an.solve_nash_care(an.LQGame(A, [B], [Q], [[R]]))
    np.testing.assert_allclose(sol.P[0], S_ref, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(sol.K[0], K_ref, rtol=1e-10, atol=1e-10)
    # A second player without any input changes nothing for the first.
    Q2 = np.eye(5)
    g2 = an.LQGame(A, [B, np.zeros((5, 1))], [Q, Q2], [[R, [[1.0]]], [0.3 * np.eye(2), [[1.0]]]])
    sol2 = an.solve_nash_care(g2)
    np.testing.assert_allclose(sol2.P[0], S_ref, rtol=1e-10, atol=1e-10)
    Acl = A - B @ K_ref
    X2 = sla.solve_continuous_lyapunov(Acl.T, -(Q2 + K_ref.T @ (0.3 * np.eye(2)) @ K_ref))
    np.testing.assert_allclose(sol2.P[1], X2, rtol=1e-10, atol=1e-10)


def test_zero_sum_game_against_hamiltonian():
    rng = np.random.default_rng(5)
    n = 4
    A = rng.standard_normal((n, n)) * 0.5
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    G = rng.standard_normal((n, n))
    Q = G @ G.T + np.eye(n)
    R1, R2 = np.eye(2), 25.0 * np.eye(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", an.IndefiniteWeightWarning)
        g = an.LQGame(A, [B1, B2], [Q, -Q], [[R1, -R2], [-R1, R2]], allow_indefinite=True)
    sol = an.solve_nash_care(g)
    # Independent: stable invariant subspace of the Hamiltonian of the minimax ARE
    # A'P + PA + Q - P (B1 R1^-1 B1' - B2 R2^-1 B2') P = 0.
    Sd = B1 @ np.linalg.solve(R1, B1.T) - B2 @ np.linalg.solve(R2, B2.T)
    H = np.block([[A, -Sd], [-Q, -A.T]])
    T, Z, k = sla.schur(H, sort="lhp")
    assert k == n
    P = Z[n:, :n] @ np.linalg.inv(Z[:n, :n])
    np.testing.assert_allclose(sol.P[0], P, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(sol.P[1], -P, rtol=1e-9, atol=1e-9)


def test_three_players_best_responses_against_drake_lqr():
    g = games.three_player_game(models.BAXTER.q3)
    sol = an.solve_nash_care(g)
    assert sol.residual <= 1e-12 and sol.spectral_abscissa < 0
    for i in range(3):
        Ai = g.A - sum(g.B[j] @ sol.K[j] for j in range(3) if j != i)
        Qi = g.Q[i] + sum(sol.K[j].T @ g.R[i][j] @ sol.K[j] for j in range(3) if j != i)
        K_ref, S_ref = LinearQuadraticRegulator(Ai, g.B[i], Qi, g.R[i][i])
        np.testing.assert_allclose(sol.P[i], S_ref, rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(sol.K[i], K_ref, rtol=1e-8, atol=1e-9)
    assert an.certify_nash(g, sol).ok


@pytest.mark.parametrize("seed", range(12))
def test_random_stabilisable_games_are_certified(seed):
    rng = np.random.default_rng(100 + seed)
    n, N = 4 + seed % 3, 2 + seed % 2
    A = rng.standard_normal((n, n))
    B = [rng.standard_normal((n, 2)) for _ in range(N)]
    Q = []
    for _ in range(N):
        G = rng.standard_normal((n, n))
        Q.append(G @ G.T / n + 0.1 * np.eye(n))
    R = [[(2.0 if i == j else 0.2) * np.eye(2) for j in range(N)] for i in range(N)]
    g = an.LQGame(A, B, Q, R)
    sol = an.solve_nash_care(g)
    cert = an.certify_nash(g, sol, n_trials=30, seed=seed)
    assert cert.stabilising and cert.relative_residual <= 1e-12
    assert max(cert.best_response_gap) < 1e-8
    assert cert.deviation_never_lower and cert.ok


def test_paper_game_solved_and_certified():
    g = games.paper_game(quiet=True)
    sol = an.solve_nash_care(g)
    assert sol.residual <= 1e-12
    assert sol.spectral_abscissa < 0
    cert = an.certify_nash(g, sol)
    assert cert.ok and max(cert.best_response_gap) < 1e-10
    # "auto" picks the equilibrium that the DRE from P(T) = 0 converges to.
    dre = an.solve_nash_care(g, method="dre")
    for p, q in zip(sol.P, dre.P):
        np.testing.assert_allclose(p, q, rtol=1e-9, atol=1e-9)


def test_finite_horizon_tends_to_the_algebraic_solution():
    g = games.default_game()
    care = an.solve_nash_care(g)
    dre = an.solve_nash_dre(g, 40.0)
    for p, q in zip(dre.P_at(0.0), care.P):
        np.testing.assert_allclose(p, q, rtol=1e-8, atol=1e-8)
    assert all(np.max(np.abs(p)) == 0.0 for p in dre.P_at(40.0))


def test_dre_finite_escape_is_reported_with_its_time():
    # A scalar zero-sum game whose maximiser is stronger: dp/dtau = q + c p^2, c > 0,
    # p = sqrt(q/c) tan(sqrt(qc) tau) escapes at tau* = pi / (2 sqrt(qc)).
    q, r1, r2 = 1.0, 1.0, 0.25
    c = 1 / r2 - 1 / r1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", an.IndefiniteWeightWarning)
        g = an.LQGame([[0.0]], [[[1.0]], [[1.0]]], [[[q]], [[-q]]],
                      [[[[r1]], [[-r2]]], [[[-r1]], [[r2]]]], allow_indefinite=True)
    T = 5.0
    tau_star = np.pi / (2 * np.sqrt(q * c))
    with pytest.raises(an.NashSolveError, match="escape in finite time") as err:
        an.solve_nash_dre(g, T)
    t_reported = float(str(err.value).split("at t = ")[1].split(" ")[0])
    assert t_reported == pytest.approx(T - tau_star, abs=1e-3)
    with pytest.raises(an.NashSolveError, match="escaped in finite time"):
        an.solve_nash_care(g, method="dre")


def test_game_cost_matches_values_and_quadrature():
    g = games.default_game()
    sol = an.solve_nash_care(g)
    e0 = np.linspace(-0.05, 0.05, 14)
    J = an.game_cost(g, sol.K, e0)
    for Ji, P in zip(J, sol.P):
        assert Ji == pytest.approx(0.5 * e0 @ P @ e0, rel=1e-10)
    # Quadrature of the running cost along e(t) = expm(A_cl t) e0, independently.
    ts = np.linspace(0, 40, 40001)
    Phi = sla.expm(sol.A_cl * (ts[1] - ts[0]))
    e, run = e0.copy(), []
    for _ in ts:
        u = [-K @ e for K in sol.K]
        run.append([0.5 * (e @ g.Q[i] @ e + sum(u[j] @ g.R[i][j] @ u[j] for j in range(2)))
                    for i in range(2)])
        e = Phi @ e
    from scipy.integrate import simpson
    Jq = simpson(np.array(run), x=ts, axis=0)
    np.testing.assert_allclose(J, Jq, rtol=1e-7)
    assert an.game_cost(g, [np.zeros((7, 14))] * 2, e0) == [float("inf")] * 2


def test_solver_errors_are_explicit():
    g = games.default_game()
    with pytest.raises(ValueError, match="method"):
        an.solve_nash_care(g, method="magic")
    with pytest.raises(ValueError, match="initial"):
        an.solve_nash_care(g, initial=[np.eye(3)])
    with pytest.raises(an.NashSolveError, match="ran out of iterations"):
        an.solve_nash_care(g, method="lyapunov", max_iter=2)
    with pytest.raises(ValueError, match="horizon"):
        an.solve_nash_dre(g, -1.0)


def test_search_finds_the_paper_equilibrium_and_continues_from_it():
    g = games.paper_game(quiet=True)
    auto = an.solve_nash_care(g)
    found = an.find_equilibria(g, n_starts=8)
    assert found and all(s.spectral_abscissa < 0 and s.residual <= s.tolerance for s in found)
    assert any(max(np.max(np.abs(a - b)) for a, b in zip(s.P, auto.P)) < 1e-8 for s in found)
    for s in found:
        assert an.certify_nash(g, s, n_trials=10).ok
    again = an.solve_nash_care(g, initial=found[0], method="newton")
    for a, b in zip(again.P, found[0].P):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-10)


def test_krylov_newton_agrees_with_dense_newton(monkeypatch):
    from baxter_nash.analysis import bench, newton
    g = bench.scaled_game(9, 3)
    dense = an.solve_nash_care(g, method="newton")
    monkeypatch.setattr(newton, "DENSE_LIMIT", 0)
    krylov = an.solve_nash_care(g, method="newton")
    assert krylov.residual <= 1e-12
    for a, b in zip(dense.P, krylov.P):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-10)
