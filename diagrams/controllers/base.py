"""The controller slot: what the closed loop offers a controller, and what it gets back.

A controller is a configuration dataclass (a tag of the scenario's `controller:` union)
with two methods: `validate()`, raising ConfigError naming its fields, and
`add_to(builder, inputs) -> ControllerOutputs`, which adds its systems to the builder,
wired from `inputs`, and returns its torque port. Adding a controller to compare is one
new class; `build_closed_loop` needs nothing else (a test adds one in the test file).
"""

from __future__ import annotations

import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import OutputPort

from analysis import LQGame, NashDRESolution, NashSolution
from systems import SmoothJointTrajectory


@dataclass
class ControllerInputs:
    """What the closed loop offers: measured state, desired trajectory, the nominal model.

    state: [q; v] as the controller measures it (the plant's state on the ideal arm).
    desired: [q_des; v_des; vdot_des] stacked, and the three parts as their own ports.
    model: the controller's own plant (finalised; never the simulated one), with
      gravity switched off when the robot adds its own gravity compensation.
    gravity_by_hardware: the robot adds g(q) to every command, so the controller's law
      must leave it out (its `model` already does).
    control_period: 0 for a continuous-time controller, else the sample period (s) at
      which the hardware holds its command.
    latency: the known delay (s) from a measurement to the torque it causes.
    """

    state: OutputPort
    desired: OutputPort
    q_desired: OutputPort
    v_desired: OutputPort
    vdot_desired: OutputPort
    trajectory: SmoothJointTrajectory
    model: MultibodyPlant
    effort_limits: np.ndarray
    gravity_by_hardware: bool
    control_period: float
    latency: float
    initial_state: np.ndarray
    duration: float

    @property
    def n(self):
        return self.model.num_velocities()


@dataclass
class GameSetup:
    """A game-theoretic controller's game, its solution, and the initial error e(0)."""

    game: LQGame
    solution: typing.Union[NashSolution, NashDRESolution]
    e0: np.ndarray

    def predicted_costs(self):
        """1/2 e0' P_i(0) e0: each player's optimal cost from e0 (spec section 3)."""
        return [0.5 * float(self.e0 @ P @ self.e0) for P in self.solution.P_at(0.0)]


@dataclass
class ControllerOutputs:
    """What a controller hands back to the closed loop.

    torque: the commanded joint torque (before the hardware slot).
    logs: ports worth logging, by name: the error `e` it acts on and each player's
      input `u1` ... `uN` for the game controllers.
    game: the game set-up, for game controllers (costs and their optima), else None.
    includes_gravity: whether `torque` contains g(q); a robot that adds its own
      gravity compensation refuses a controller that does (double compensation).
    design_A_cl: the error dynamics the controller is designed for, e' = A_cl e, on its
      nominal model (None when it has no linear design).
    """

    torque: OutputPort
    logs: dict = field(default_factory=dict)
    game: typing.Optional[GameSetup] = None
    includes_gravity: bool = True
    design_A_cl: typing.Optional[np.ndarray] = None


def pd_error_dynamics(kp, kd):
    """A of e' = A e for e = [e1; e1'] under e1'' + kd e1' + kp e1 = 0, per joint."""
    n = len(kp)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(kp), -np.diag(kd)]])


def initial_error(D, trajectory, x0):
    """e(0) = D [q_des(0); v_des(0); q(0); v(0)] for an error map D (eqs. (2)-(3))."""
    q_des, v_des, _ = trajectory.eval(0.0)
    return D @ np.concatenate([q_des, v_des, x0])
