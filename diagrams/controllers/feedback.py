"""Building blocks of the linear-feedback controllers: the error, the players, the law.

    desired, state ──► TrackingError ──► e ──► NashPlayer i ──► u_i ──┐
    vdot_des ─────────────────────────────────────────────────────────┴► AccelerationCommand
        ──► vdot_des - sum_i u_i ──► InverseDynamics (controller's model) ──► tau   (eq. (8))
"""

from __future__ import annotations

from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.primitives import Multiplexer

from systems import AccelerationCommand, NashPlayer, ScheduledNashPlayer, TrackingError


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
    law.plant_model = inputs.model   # InverseDynamics does not keep its plant alive
    builder.Connect(inputs.state, law.get_input_port_estimated_state())
    builder.Connect(command.vdot_command, law.get_input_port_desired_acceleration())
    return law.get_output_port_generalized_force()
