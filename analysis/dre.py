"""The coupled Riccati differential equations (26)-(29), integrated backward from P(T) = 0.

With tau = T - t, dP_i/dtau equals the algebraic residual F_i(P) (spec section 3): the
finite-horizon game's P_i(t), and, run long enough, the paper's way to the
infinite-horizon solution (its steady state).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from baxter_nash.analysis.lq_game import LQGame
from baxter_nash.analysis.solution import NashDRESolution, NashSolveError, SolverAttemptError
from baxter_nash.analysis.threads import small_matrices


def _unpack(y, game):
    return list(y.reshape(game.N, game.n, game.n))


def escape_bound(game: LQGame):
    """|P| above which the backward integration is taken to escape in finite time."""
    return 1e8 * max(1.0, max(float(np.max(np.abs(q))) for q in game.Q))


def integrate_dre(game: LQGame, tau_end, rtol, atol, dense, stop_at_steady=None):
    """solve_ivp of the DREs over tau in [0, tau_end]; returns (solution, escaped).

    stop_at_steady: stop once the relative residual falls below this value.
    """
    bound = escape_bound(game)

    def rhs(tau, y):
        return game.residuals(_unpack(y, game)).ravel()

    def escape(tau, y):
        return bound - np.max(np.abs(y))
    escape.terminal = True
    events = [escape]
    if stop_at_steady is not None:
        def steady(tau, y):
            return game.relative_residual(_unpack(y, game)) - stop_at_steady
        steady.terminal = True
        steady.direction = -1
        events.append(steady)
    sol = solve_ivp(rhs, (0.0, tau_end), np.zeros(game.N * game.n * game.n), method="DOP853",
                    rtol=rtol, atol=atol, dense_output=dense, events=events)
    escaped = len(sol.t_events[0]) > 0 or not sol.success
    return sol, escaped


def dre_steady_state(game: LQGame, label, tau_max=None):
    """The DREs' steady state (relative residual 1e-8), or SolverAttemptError."""
    scale = max(1.0, np.linalg.norm(game.A, 2)) + max(np.linalg.norm(s, 2) for s in game.S)
    tau_max = tau_max or 2e3 / max(1e-3, min(1.0, scale)) + 2e3
    sol, escaped = integrate_dre(game, tau_max, 1e-9, 1e-12, False, stop_at_steady=1e-8)
    if escaped:
        raise SolverAttemptError(f"{label}: escaped in finite time ({sol.t[-1]:.6g} before "
                                 "the horizon's end, the DRE from P(T) = 0 blows up)")
    if len(sol.t_events[1]) == 0:
        P = _unpack(sol.y[:, -1], game)
        raise SolverAttemptError(f"{label}: no steady state within {tau_max:.3g} time units "
                                 f"(relative residual {game.relative_residual(P):.3g})")
    return _unpack(sol.y_events[1][0], game)


@small_matrices
def solve_nash_dre(game: LQGame, horizon, rtol=1e-11, atol=1e-13):
    """Coupled DREs (26)-(29) on [0, horizon] with P_i(horizon) = 0, dense output.

    Raises NashSolveError on a finite escape, giving the time t at which P blows up.
    """
    if not isinstance(game, LQGame):
        raise TypeError(f"game: expected an analysis.LQGame, got {type(game).__name__}")
    if not (np.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon: must be a positive finite time, got {horizon}")
    sol, escaped = integrate_dre(game, float(horizon), rtol, atol, True)
    if escaped:
        t = float(horizon) - sol.t[-1]
        raise NashSolveError(f"solve_nash_dre: the coupled DREs escape in finite time: "
                             f"|P| exceeds {escape_bound(game):.3g} at t = {t:.6g} "
                             f"(horizon {horizon})",
                             [f"backward integration stopped {sol.t[-1]:.6g} before T"])
    return NashDRESolution(game, float(horizon), sol.sol, np.asarray(sol.t))
