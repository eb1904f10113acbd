"""Stabilising solutions of the N-player coupled Riccati equations (spec section 3).

Algebraic (infinite horizon):  0 = A_cl' P_i + P_i A_cl + Q_i + P_i S_i P_i
                                   + sum_{j != i} P_j S_ij P_j,  A_cl = A - sum_j S_j P_j
Differential (finite horizon): -P_i' = (same right side),  P_i(T) = 0   (eqs. (26)-(29)),
see `analysis.dre.solve_nash_dre`.

Only stabilising solutions (A_cl Hurwitz) whose residual is within tolerance are ever
returned; every other outcome raises NashSolveError with the log of what was tried.
"""

from __future__ import annotations

import numpy as np

from baxter_nash.analysis.dre import dre_steady_state
from baxter_nash.analysis.equilibria import find_equilibria
from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.lyapunov import lyapunov_iterations, team_start
from baxter_nash.analysis.newton import newton
from baxter_nash.analysis.subgames import solve_subgames, split
from baxter_nash.analysis.threads import small_matrices
from baxter_nash.analysis.solution import (NashSolution, NashSolveError, SolverAttemptError,
                                           accept_solution)

METHODS = ("auto", "newton", "lyapunov", "dre")
NEWTON_MAX_ITER = 100         # iterations when max_iter is not given
LYAPUNOV_MAX_ITER = 500


def _check_arguments(game, method, initial, tol, max_iter):
    if not isinstance(game, LQGame):
        raise TypeError(f"game: expected an analysis.LQGame, got {type(game).__name__}")
    if method not in METHODS:
        raise ValueError(f"method: {method!r} is not one of {', '.join(METHODS)}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise ValueError(f"tol: {tol!r} is invalid; give a relative residual in (0, 1), "
                         "e.g. 1e-12")
    if max_iter is not None and (isinstance(max_iter, bool) or not isinstance(max_iter, int)
                                 or max_iter < 1):
        raise ValueError(f"max_iter: {max_iter!r} is invalid; give a positive integer")
    if initial is None:
        return None
    initial = [np.array(p, dtype=float) for p in
               (initial.P if isinstance(initial, NashSolution) else initial)]
    if len(initial) != game.N or any(p.shape != (game.n, game.n) for p in initial):
        raise ValueError(f"initial: expected {game.N} matrices of shape ({game.n}, {game.n})")
    return initial


class _Strategies:
    """The strategies solve_nash_care chains; each returns a NashSolution or None and
    records in `attempts` how it ended."""

    def __init__(self, game, tol, max_iter):
        self.game, self.tol, self.max_iter = game, tol, max_iter
        self.attempts = []

    def _run(self, label, fn):
        try:
            P, it = fn()
            return accept_solution(self.game, P, self.tol, it, label.split(" ")[0], label,
                                   self.attempts + [f"{label}: converged in {it} iterations"])
        except SolverAttemptError as failure:
            self.attempts.append(str(failure))
            return None

    def subgames(self):
        parts = split(self.game)
        if parts is None:
            return None
        label = f"newton on {parts.count} independent subgames from their team start"
        return self._run(label, lambda: solve_subgames(self.game, parts, self.tol,
                                                       self.max_iter or NEWTON_MAX_ITER, label))

    def start(self):
        X = team_start(self.game)
        if X is None:
            self.attempts.append("team start: the team LQR gains do not stabilise")
        return X

    def newton(self, P0, label):
        return self._run(label, lambda: newton(self.game, P0, self.tol, self.max_iter or NEWTON_MAX_ITER,
                                               label))

    def lyapunov(self, P0, label):
        def fn():
            P, it = lyapunov_iterations(self.game, P0, max(self.tol, 1e-6),
                                        self.max_iter or LYAPUNOV_MAX_ITER, label)
            P, it2 = newton(self.game, P, self.tol, 30, label + " (Newton polish)")
            return P, it + it2
        return self._run(label, fn)

    def dre(self, label):
        def fn():
            P = dre_steady_state(self.game, label)
            return newton(self.game, P, self.tol, 30, label + " (Newton polish)")
        return self._run(label, fn)

    def search(self):
        found = find_equilibria(self.game, tol=self.tol, try_dre=False)
        if not found:
            self.attempts.append("multi-start search: no stabilising solution found")
            return None
        sol = found[0]
        sol.method = "search"
        sol.attempts = self.attempts + [f"multi-start search: {len(found)} equilibria"]
        return sol


def _auto(s, initial):
    sol = s.newton(initial, "newton from initial") if initial is not None else None
    if sol is None:
        P0 = s.start()
        if P0 is not None:
            sol = s.newton(P0, "newton from team start") or s.lyapunov(
                P0, "lyapunov from team start")
    return sol or s.dre("dre") or s.search()


def solve_nash_care(game: LQGame, method="auto", initial=None, tol=1e-12, max_iter=None):
    """Stabilising solution of the coupled AREs (spec section 3).

    method:
      "newton"   Newton's method on the coupled equations (dense Jacobian for small
                 games, GMRES with a Lyapunov preconditioner for large ones), from
                 `initial` or from the team start (see `analysis.lyapunov.team_start`).
      "lyapunov" Lyapunov iterations (Li-Gajic): P_i <- cost of player i under the gains
                 of the previous iterate; polished by Newton once close.
      "dre"      the paper's way: integrate the coupled DREs backward from P(T) = 0 to
                 steady state, then polish with Newton to `tol`.
      "auto"     Newton from `initial` if given; else, on a game that splits into
                 independent subgames of one size (the presets' games split per joint),
                 Newton from the team start on all of them at once
                 (`analysis.subgames`); else Newton from the team start; else
                 Lyapunov iterations then Newton; else the DRE limit; else a multi-start
                 search (`find_equilibria`). The first stabilising answer wins.

    tol: the relative residual to reach, raised to the rounding floor of the game where
    that is larger (`LQGame.residual_floor`; the solution records both). max_iter: the
    iteration limit of Newton (default 100) or of the Lyapunov iterations (500).

    Which equilibrium "auto" picks when there are several: the one Newton's method
    reaches from the team-optimal start (each player's cost under the cooperative LQR),
    a stabilising point; in the presets and tests this coincides with the limit of
    the finite-horizon game (the "dre" method), which is the equilibrium the paper means.
    To pick another, list them with `find_equilibria` and pass one as `initial`.
    """
    initial = _check_arguments(game, method, initial, tol, max_iter)
    s = _Strategies(game, tol, max_iter)
    sol = s.subgames() if method == "auto" and initial is None else None
    if sol is None:
        sol = _solve_whole(s, method, initial)
    if sol is None:
        raise NashSolveError(f"solve_nash_care(method={method!r}): no stabilising solution "
                             "of the coupled AREs was reached", s.attempts)
    return sol


@small_matrices
def _solve_whole(s, method, initial):
    """The strategies on the whole game, on one BLAS thread (`analysis.threads`: its
    dense Newton system, 210 unknowns for the paper game, gains nothing from a second
    thread and waits for it under load; the subgames' stacks are too small for BLAS to
    thread)."""
    if method == "dre":
        return s.dre("dre")
    if method == "auto":
        return _auto(s, initial)
    P0 = initial if initial is not None else s.start()
    run = s.newton if method == "newton" else s.lyapunov
    return run(P0, method) if P0 is not None else None
