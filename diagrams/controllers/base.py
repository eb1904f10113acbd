"""The controller slot: what the closed loop offers a controller, and what it gets back.

A controller is a configuration dataclass (a tag of the scenario's `controller:` union)
with `validate(prefix, n_joints)`, raising ConfigError naming its fields, and
`add_to(builder, inputs) -> ControllerOutputs`, which adds its systems to the builder,
wired from `inputs`, and returns its torque port. Adding a controller to compare is one
new class; `build_closed_loop` needs nothing else (a test adds one in the test file).
The package's controllers also give `design(model, duration)`, their linear design asked
of the configuration and the controller's model plant (no diagram is built), and
`label()`, their short name in tables and figures.
"""

from __future__ import annotations

import collections
import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import OutputPort

from baxter_nash.analysis import LQGame, NashDRESolution, NashSolution
from baxter_nash.systems import SmoothJointTrajectory


@dataclass
class ControllerInputs:
    """What the closed loop offers: measured state, desired trajectory, the nominal model.

    state: [q; v] as the controller measures it (the plant's state on the ideal arm).
    desired: [q_des; v_des; vdot_des] stacked, and the three parts as their own ports.
    model: the controller's own plant (finalised; never the simulated one), with
      gravity switched off when the robot adds its own gravity compensation;
      model_with_gravity: the same model with gravity, always; make_model(gravity,
      damping): a new plant of the same model, with or without gravity and joint damping.
    gravity_by_hardware: the robot adds g(q) to every command, so the controller's law
      must leave it out (its `model` already does).
    control_period: 0 for a continuous-time controller, else the sample period (s) at
      which the hardware holds its command.
    measurement_age: how old (s) the measured state is at a control tick.
    command_latency: how long (s) after a tick its command acts.
    arm: the arm's models.ArmDescription (its joints, home posture and the games'
      per-joint weights).
    """

    state: OutputPort
    desired: OutputPort
    q_desired: OutputPort
    v_desired: OutputPort
    vdot_desired: OutputPort
    trajectory: SmoothJointTrajectory
    model: MultibodyPlant
    model_with_gravity: MultibodyPlant
    make_model: typing.Callable      # (gravity=True, damping=True) -> another such plant
    effort_limits: np.ndarray
    gravity_by_hardware: bool
    control_period: float
    measurement_age: float
    command_latency: float
    initial_state: np.ndarray
    duration: float
    arm: typing.Any = None

    @property
    def n(self):
        return self.model.num_velocities()


@dataclass
class GameSetup:
    """A game-theoretic controller's LQ game, its solution, and the initial error e(0)."""

    lq_game: LQGame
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
    setup: the game set-up, for game controllers (costs and their optima), else None.
    includes_gravity: whether `torque` contains g(q); a robot that adds its own
      gravity compensation refuses a controller that does (double compensation).
    design: the linear error dynamics the controller is designed for, on its nominal
      model (None when it has no linear design).
    """

    torque: OutputPort
    logs: dict = field(default_factory=dict)
    setup: typing.Optional[GameSetup] = None
    includes_gravity: bool = True
    design: typing.Optional["LinearDesign"] = None


@dataclass
class LinearDesign:
    """e' = A e + B w with the correction w = -K e: a controller's design, in its own
    error coordinates (`labels`), on its nominal model."""

    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    labels: tuple = ()

    @property
    def A_cl(self):
        return self.A - self.B @ self.K


def pd_design(kp, kd, inertia=None, damping=None):
    """The PD's design in e = [e1; e1']: e1'' = -(kp e1 + kd e1') for a computed-torque
    PD (inertia None), or, for a PD acting on the arm directly, the same through M^-1
    with the joints' own damping: e1'' = -M^-1 (kp e1 + (kd + D) e1')."""
    n = len(kp)
    I, Z = np.eye(n), np.zeros((n, n))
    A = np.block([[Z, I], [Z, Z]])
    B = np.vstack([Z, I])
    gain = np.hstack([np.diag(kp), np.diag(kd)])
    if inertia is not None:
        M_inv = np.linalg.inv(inertia)
        A[n:, n:] = -M_inv @ np.diag(damping)
        gain = M_inv @ gain
    return LinearDesign(A, B, gain)


def initial_error(D, trajectory, x0):
    """e(0) = D [q_des(0); v_des(0); q(0); v(0)] for an error map D (eqs. (2)-(3))."""
    q_des, v_des, _ = trajectory.eval(0.0)
    return D @ np.concatenate([q_des, v_des, x0])


class SolvedGames:
    """A bounded cache of a controller's solved games, keyed by its settings' text: a
    rebuilt loop does not solve again, and a long-lived campaign worker keeps at most
    `maxsize` (the least recently used go first)."""

    def __init__(self, maxsize=32):
        self.maxsize = maxsize
        self._solved = collections.OrderedDict()

    def get(self, key, solve):
        """The cached value of `key`, or solve() stored under it."""
        if key in self._solved:
            self._solved.move_to_end(key)
            return self._solved[key]
        value = self._solved[key] = solve()
        if len(self._solved) > self.maxsize:
            self._solved.popitem(last=False)
        return value


def label_of(controller):
    """The controller's label(): its short name in tables, figures and summaries (a
    controller from outside the package without one is named by its class)."""
    label = getattr(controller, "label", None)
    return label() if callable(label) else type(controller).__name__
