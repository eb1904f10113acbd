"""Enumerating the stabilising feedback Nash equilibria of a game (spec section 3).

Games can have several stabilising solutions of the coupled AREs, each a Nash
equilibrium. For scalar two-player games the equations are two quadratics in
(p_1, p_2): their resultant is a quartic in p_1, so the enumeration is exact. Otherwise
this is a multi-start search (Newton's method from many starts): it reports every
distinct equilibrium it finds, and cannot prove that none was missed.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import polynomial as npoly

from baxter_nash.analysis.dre import dre_steady_state
from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.lyapunov import team_start
from baxter_nash.analysis.newton import newton
from baxter_nash.analysis.solution import SolverAttemptError, accept_solution


def same_equilibrium(a, b):
    """Whether two solutions are one equilibrium, to what their residuals allow.

    Newton converges only linearly to a multiple root, so two polishes of a double
    root agree to about the square root of their residual, not to the residual.
    """
    scale = max(1.0, max(np.max(np.abs(p)) for p in a.P))
    rel = max(1e-6, 100.0 * np.sqrt(max(a.residual, b.residual)))
    return max(np.max(np.abs(x - y)) for x, y in zip(a.P, b.P)) <= rel * scale


def _polish(game, P0, tol, label):
    try:
        P, it = newton(game, P0, tol, 60, label)
        return accept_solution(game, P, tol, it, label, label)
    except (SolverAttemptError, np.linalg.LinAlgError):
        return None


def _scalar_two_player_candidates(game):
    """All real solutions (p1, p2) of the two scalar coupled AREs, via the resultant."""
    a = float(game.A[0, 0])
    s1, s2 = float(game.S[0][0, 0]), float(game.S[1][0, 0])
    s12, s21 = float(game.Sij[0][1][0, 0]), float(game.Sij[1][0][0, 0])
    q1, q2 = float(game.Q[0][0, 0]), float(game.Q[1][0, 0])
    # F1 = c2 p2^2 + c1 p2 + c0 and F2 = d2 p2^2 + d1 p2 + d0, coefficients in p1
    # (numpy.polynomial convention: lowest degree first).
    c2, c1, c0 = np.array([s12]), np.array([0.0, -2 * s2]), np.array([q1, 2 * a, -s1])
    d2, d1, d0 = np.array([-s2]), np.array([2 * a, -2 * s1]), np.array([q2, 0.0, s21])
    m = npoly.polymul
    sub = npoly.polysub
    r1 = sub(m(c2, d0), m(c0, d2))
    r2 = sub(m(c2, d1), m(c1, d2))
    r3 = sub(m(c1, d0), m(c0, d1))
    res = sub(m(r1, r1), m(r2, r3))
    res = np.trim_zeros(res, "b")
    if res.size == 0 or np.all(np.abs(res) < 1e-300):
        return None
    cands = []
    for p1 in npoly.polyroots(res) if res.size > 1 else []:
        if abs(p1.imag) > 1e-4 * max(1.0, abs(p1)):      # Newton polishes the rest
            continue
        p1 = p1.real
        coeffs = [npoly.polyval(p1, d0), npoly.polyval(p1, d1), npoly.polyval(p1, d2)]
        roots = npoly.polyroots(np.trim_zeros(np.array(coeffs), "b")) if abs(coeffs[2]) + abs(coeffs[1]) > 0 else []
        for p2 in roots:
            if abs(p2.imag) > 1e-4 * max(1.0, abs(p2)):
                continue
            cands.append((p1, p2.real))
    return cands


def find_equilibria(game: LQGame, n_starts=32, seed=0, tol=1e-12, try_dre=True):
    """Every distinct stabilising feedback Nash equilibrium found, as NashSolutions.

    Numerically equal solutions are merged (`same_equilibrium`): a double root is one
    equilibrium.

    Scalar two-player games: exact (all real roots of the resultant quartic, each
    polished by Newton and kept when stabilising). Otherwise a search: Newton's method
    from the team start, from the DRE limit (the paper's equilibrium), and from
    `n_starts` random symmetric starts scaled to the team start (try_dre=False skips
    the DRE start). The list is sorted by
    spectral abscissa (most stable first). Continue from one with
    `solve_nash_care(game, initial=solution)`.
    """
    if not isinstance(game, LQGame):
        raise TypeError(f"game: expected an analysis.LQGame, got {type(game).__name__}")
    found = []

    def add(sol, how):
        if sol is not None and not any(same_equilibrium(sol, s) for s in found):
            sol.method = how
            found.append(sol)

    if game.n == 1 and game.N == 2 and all(b.shape[1] == 1 for b in game.B):
        cands = _scalar_two_player_candidates(game)
        if cands is not None:
            for p1, p2 in cands:
                add(_polish(game, [np.array([[p1]]), np.array([[p2]])], tol, "exact"), "exact")
            return sorted(found, key=lambda s: s.spectral_abscissa)
    X = team_start(game)
    if X is not None:
        add(_polish(game, X, tol, "team start"), "newton from team start")
    if try_dre:
        try:
            P = dre_steady_state(game, "dre")
            add(_polish(game, P, tol, "dre"), "dre limit")
        except SolverAttemptError:
            pass
    rng = np.random.default_rng(seed)
    scale = max(1.0, max(np.max(np.abs(x)) for x in X)) if X is not None else 1.0
    n = game.n
    for k in range(n_starts):
        P0 = []
        for i in range(game.N):
            G = rng.standard_normal((n, n))
            M = G @ G.T / n if k % 2 == 0 else 0.5 * (G + G.T)
            P0.append(scale * 10.0 ** rng.uniform(-1, 1) * M)
        add(_polish(game, P0, tol, "random start"), "newton from random start")
    return sorted(found, key=lambda s: s.spectral_abscissa)
