"""Building blocks of the linear-feedback controllers: the error, the players, the law.

    desired, state ──► TrackingError ──► e ──► NashPlayer i ──► u_i ──┐
    vdot_des ─────────────────────────────────────────────────────────┴► AccelerationCommand
        ──► vdot_des - sum_i u_i ──► InverseDynamics (controller's model) ──► tau   (eq. (8))
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from baxter_nash.systems import (AccelerationCommand, DesiredTrajectory, NashPlayer,
                                 ScheduledNashPlayer, StatePredictor, TrackingError)

from baxter_nash.diagrams.controllers.base import ControllerInputs


def add_tracking_error(builder, inputs, alpha, name="tracking_error"):
    """TrackingError (eqs. (2)-(3)) fed by [q_des; v_des] and the measured state."""
    n = inputs.n
    error = builder.AddNamedSystem(name, TrackingError(alpha))
    mux = builder.AddNamedSystem(f"{name}_inputs", Multiplexer([n, n, 2 * n]))
    builder.Connect(inputs.q_desired, mux.get_input_port(0))
    builder.Connect(inputs.v_desired, mux.get_input_port(1))
    builder.Connect(inputs.state, mux.get_input_port(2))
    builder.Connect(mux.get_output_port(), error.reference_and_state)
    return error


class _GainSchedule:
    """K_i(t) of a finite-horizon solution, evaluated once per time for all players."""

    def __init__(self, solution):
        self.solution = solution
        self._t, self._K = None, None

    def gains(self, t):
        if t != self._t:
            self._t, self._K = t, self.solution.K_at(min(t, self.solution.horizon))
        return self._K

    def player(self, i):
        return lambda t: self.gains(t)[i]


def add_players(builder, e_port, solution, n_players, prefix="player"):
    """One NashPlayer per player on `e_port`: constant K_i, or K_i(t) when the solution
    is time-varying; returns the systems (their `u` ports are the players' inputs)."""
    schedule = _GainSchedule(solution) if solution.time_varying else None
    players = []
    for i in range(n_players):
        system = (ScheduledNashPlayer(schedule.player(i)) if schedule
                  else NashPlayer(solution.K_at(0.0)[i]))
        players.append(builder.AddNamedSystem(f"{prefix}_{i + 1}", system))
        builder.Connect(e_port, players[-1].e)
    return players


def add_computed_torque(builder, inputs, vdot_desired, u_ports, name="torque_law"):
    """tau = ID(q, v, vdot_des - sum_i u_i) on the controller's model (eq. (8))."""
    n = inputs.n
    command = builder.AddNamedSystem(f"{name}_acceleration",
                                     AccelerationCommand(n, len(u_ports)))
    mux = builder.AddNamedSystem(f"{name}_inputs", Multiplexer([n] * (1 + len(u_ports))))
    builder.Connect(vdot_desired, mux.get_input_port(0))
    for i, u in enumerate(u_ports):
        builder.Connect(u, mux.get_input_port(i + 1))
    builder.Connect(mux.get_output_port(), command.acceleration_and_players)
    law = builder.AddNamedSystem(name, InverseDynamics(inputs.model))
    builder.Connect(inputs.state, law.get_input_port_estimated_state())
    builder.Connect(command.vdot_command, law.get_input_port_desired_acceleration())
    return law.get_output_port_generalized_force(), command.vdot_command


@dataclass
class LatencyCompensation:
    """The inputs as the controller acts on them, and the predictor to feed its command."""

    inputs: ControllerInputs
    predictor: StatePredictor


def compensate_latency(builder, inputs):
    """The desired trajectory led by the command latency, and the measured state carried
    over the loop delay by the commands in flight; None for a continuous controller or
    one without delay."""
    h = inputs.control_period
    delay = inputs.measurement_age + inputs.command_latency
    if not h or delay <= 0:
        return None
    n = inputs.n
    predictor = builder.AddNamedSystem("state_predictor", StatePredictor(
        n, h, int(round(delay / h))))
    builder.Connect(inputs.state, predictor.measured_state)
    source = builder.AddNamedSystem("desired_ahead", DesiredTrajectory(
        inputs.trajectory, lead=inputs.command_latency))
    parts = builder.AddNamedSystem("desired_ahead_parts", Demultiplexer([n, n, n]))
    builder.Connect(source.desired, parts.get_input_port())
    ahead = dataclasses.replace(
        inputs, state=predictor.predicted_state, desired=source.desired,
        q_desired=parts.get_output_port(0), v_desired=parts.get_output_port(1),
        vdot_desired=parts.get_output_port(2))
    return LatencyCompensation(ahead, predictor)


def add_game_controller(builder, inputs, game, solution, alpha, latency_compensation=False):
    """The paper's loop for any linear-feedback game solution (Nash or team): the error,
    one player per input, the computed-torque law; returns its ControllerOutputs."""
    from baxter_nash.diagrams.controllers.base import GameSetup, initial_error

    seen = compensate_latency(builder, inputs) if latency_compensation else None
    acting = seen.inputs if seen else inputs
    error = add_tracking_error(builder, acting, alpha * np.eye(inputs.n))
    players = add_players(builder, error.e, solution, game.N)
    torque, command = add_computed_torque(builder, acting, acting.vdot_desired,
                                          [p.u for p in players])
    if seen:
        builder.Connect(command, seen.predictor.acceleration)
    e0 = initial_error(error.D, inputs.trajectory, inputs.initial_state)
    return game_outputs(inputs, torque, error.e, players, GameSetup(game, solution, e0))


def game_design(game, solution):
    """A game controller's linear design at t = 0: e' = A e + B_1 w, w = -sum_i K_i e."""
    from baxter_nash.diagrams.controllers.base import LinearDesign
    return LinearDesign(game.A, game.B[0], sum(solution.K_at(0.0)))


class GameController:
    """What the game controllers share: their linear design is that of their solved game
    (`self.solve(duration)`), whatever the model."""

    def design(self, model, duration=None, arm=None):
        """e' = A e + B_1 w, w = -sum_i K_i(0) e of the solved game on `arm` (Baxter by
        default; model-free otherwise)."""
        from baxter_nash import models
        return game_design(*self.solve(duration, arm or models.BAXTER))


def game_outputs(inputs, torque, e_port, players, setup):
    """A game controller's ControllerOutputs: its torque, the error its players act on
    and their inputs as logs, its game set-up, and its linear design at t = 0."""
    from baxter_nash.diagrams.controllers.base import ControllerOutputs
    logs = {"e": e_port, **{f"u{i + 1}": p.u for i, p in enumerate(players)}}
    return ControllerOutputs(torque=torque, logs=logs, setup=setup,
                             includes_gravity=not inputs.gravity_by_hardware,
                             design=game_design(setup.lq_game, setup.solution))
