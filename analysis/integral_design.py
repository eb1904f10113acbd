"""The NashIntegral design: how much integral weight, at what input weight, holds the arm.

The paper's game, augmented with z = int e1 (analysis.games.integral_game), needs weights
of its own. They are derived here, as alpha is (analysis.alpha_choice): the design model
error is the one the project reports the paper's law sagging under (the true arm 20 %
heavier with an unmodelled 1 kg at the gripper, the controller on the nominal model),
which enters the error system as a constant acceleration d on every joint at the held
posture. For input weights R_ij scaled by s (gentlest first) and integral weights
(w, w/2) (player 1 weights z as Q weights e, player 2 half as much, as Q22 = Q11 / 2),
the linear closed loop is started at rest under d; the design is the gentlest s, and at
it the smallest w, for which the error never exceeds the paper's own initial error
(0.05 rad, so the sag is no larger than the errors the paper starts from), is back
within Baxter's SDK position tolerance (0.5 deg) by the time alpha settles an initial
error (5 s), and needs a peak correction inside each joint's effort budget.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baxter_nash.analysis.alpha_choice import SETTLE_TIME_S, sampled_response, settling_time
from baxter_nash.analysis.coupled_riccati import solve_nash_care
from baxter_nash.analysis.games import integral_game

SDK_TOLERANCE_RAD = np.deg2rad(0.5)
PEAK_ERROR_RAD = 0.05
R_SCALES = (1.0, 0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3, 3e-4, 1e-4)
INTEGRAL_WEIGHTS = (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 1e4)

# The design derived by choose_integral_design for the paper's game on Baxter's arm
# (tests/test_controllers.py re-derives it from the arm model).
R_SCALE = 0.01
INTEGRAL_WEIGHT = 3000.0


@dataclass
class IntegralDesign:
    r_scale: float
    integral_weight: float
    table: list      # rows (r_scale, w, peak error, settling time, correction / budget, abscissa)


def disturbance_response(game, disturbance, t_end, n_samples=2001):
    """Times, e1(t) and the correction sum_i u_i(t) of the closed loop of `game` (on the
    integral-augmented error system) from rest under a constant acceleration d."""
    sol = solve_nash_care(game)
    n = game.n // 3
    B = game.B[0]
    M = np.zeros((game.n + 1, game.n + 1))
    M[:game.n, :game.n] = sol.A_cl
    M[:game.n, game.n] = -B @ disturbance      # e2' = ... - d: the arm is pushed off q_des
    x0 = np.zeros(game.n + 1)
    x0[-1] = 1.0                                # the constant input, carried as a state
    ts, X = sampled_response(M, x0, t_end, n_samples)
    E = X[:, :game.n]
    return ts, E[:, n:2 * n], -E @ sum(sol.K).T, sol


def choose_integral_design(base_game, alpha, disturbance, accel_budget,
                           r_scales=R_SCALES, weights=INTEGRAL_WEIGHTS):
    """The gentlest (r_scale, w) that settles the design disturbance (module docstring).

    disturbance: the constant acceleration (rad/s^2 per joint) of the design model
    error at the held posture; accel_budget: per joint, the effort limit over the
    largest mass-matrix row sum (rad/s^2).
    """
    budget = np.asarray(accel_budget, dtype=float)
    rows = []
    for s in r_scales:
        for w in weights:
            game = integral_game(base_game, [w, w / 2], alpha, r_scale=s)
            ts, e1, U, sol = disturbance_response(game, np.asarray(disturbance), 3 * SETTLE_TIME_S)
            peak = float(np.max(np.abs(e1)))
            t_settle = settling_time(ts, e1, SDK_TOLERANCE_RAD)
            ratio = float(np.max(np.max(np.abs(U), axis=0) / budget))
            rows.append((s, w, peak, t_settle, ratio, sol.spectral_abscissa))
            if peak <= PEAK_ERROR_RAD and t_settle <= SETTLE_TIME_S and ratio <= 1.0:
                return IntegralDesign(s, w, rows)
    raise ValueError("disturbance: no design on the grid settles it within the budget; "
                     "widen r_scales or weights")
