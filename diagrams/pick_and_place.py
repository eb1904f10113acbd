"""The closed loop: Baxter in a MultibodyPlant, driven by the Nash players' torque law."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

import analysis as an
import models
from analysis import presets
from systems import DesiredTrajectory, GameCost, NashPlayer, NashTorqueLaw, TrackingError

from .config import ConfigError, ScenarioConfig
from .task import plan_pick_and_place


@dataclass
class Handles:
    """Named pieces of a built closed loop (and what was solved to build it)."""

    diagram: object
    plant: object
    scene_graph: object
    arm: object
    controller_plant: object
    desired: object
    tracking_error: object
    players: list
    torque_law: object
    cost: object
    loggers: dict
    game: object
    solution: object                  # NashSolution, or NashDRESolution (finite horizon)
    trajectory: object
    plan: object = None
    config: ScenarioConfig = None
    x0: np.ndarray = None
    e0: np.ndarray = None
    extra: dict = field(default_factory=dict)


class GainSchedule:
    """K_i(t) of a finite-horizon solution, evaluated once per time for all players."""

    def __init__(self, solution):
        self.solution = solution
        self._t, self._K = None, None

    def gains(self, t):
        if t != self._t:
            self._t, self._K = t, self.solution.K(min(t, self.solution.horizon))
        return self._K

    def player(self, i):
        return lambda t: self.gains(t)[i]


def _weights_message(msg):
    """A GameSpecError about the weights game, in the config's field names."""
    names = {"Q[0]": "weights.q11/q12/q22", "Q[1]": "weights.l11/l12/l22",
             "R[0][0]": "weights.r11", "R[0][1]": "weights.r12", "R[1][0]": "weights.r21",
             "R[1][1]": "weights.r22", "pass allow_indefinite=True": "set "
             "weights.allow_indefinite: true"}
    for k, v in names.items():
        msg = msg.replace(k, v)
    return msg


def solve_game(config):
    """The game of the config and its solution (constant gains or the DRE's K_i(t))."""
    if config.weights is not None:
        Q, L, R = config.weights.matrices()
        try:
            game = presets.game_from_weights([Q, L], R, config.alpha,
                                             allow_indefinite=config.weights.allow_indefinite)
        except an.GameSpecError as exc:
            raise ConfigError(_weights_message(str(exc))) from None
    else:
        game = presets.preset_game(config.preset, config.alpha, config.n_players)
    if config.horizon == "finite":
        return game, an.solve_nash_dre(game, config.duration)
    return game, an.solve_nash_care(game)


def make_arm_plant(model_config, time_step=0.0):
    """A standalone, finalised arm plant (the controller's model)."""
    plant = MultibodyPlant(time_step)
    arm = models.add_baxter_arm(plant, mass_scale=model_config.mass_scale,
                                payload_kg=model_config.payload_kg)
    plant.Finalize()
    return plant, arm


def check_trajectory(trajectory, lower, upper, dt=0.01):
    """ConfigError if the desired trajectory leaves the joint limits anywhere."""
    times = np.arange(trajectory.start_time, trajectory.end_time + dt, dt)
    Q = trajectory.sample(times)[0]
    for k in range(Q.shape[1]):
        bad = np.nonzero((Q[:, k] < lower[k]) | (Q[:, k] > upper[k]))[0]
        if bad.size:
            i = bad[0]
            raise ConfigError(
                f"trajectory: joint {models.SHORT_NAMES[k]} reaches {Q[i, k]:.4f} rad at "
                f"t = {times[i]:.2f} s, outside its limits [{lower[k]:.4f}, {upper[k]:.4f}]; "
                "plan the waypoints inside the limits")


def initial_state(config, trajectory):
    """q(0) = q_des(0) + initial_error * U(0,1)^7 (seeded), v(0) = 0, as in the paper."""
    rng = np.random.default_rng(config.seed)
    q_des = trajectory.eval(0.0)[0]
    q0 = q_des + config.initial_error * rng.uniform(0.0, 1.0, size=q_des.shape)
    return np.concatenate([q0, np.zeros_like(q0)])


def _scenario(builder, config, trajectory):
    """What both closed loops share: the planned (or given) trajectory checked against
    the joint limits, the simulated plant, its desired-trajectory source, and the
    controller's own plant."""
    config.validate()
    plan = None
    if trajectory is None:
        plan = plan_pick_and_place(float(config.trajectory_duration))
        trajectory = plan.trajectory
    plant, scene_graph, arm = _add_plant(builder, config)
    lim = models.arm_limits(plant, arm)
    check_trajectory(trajectory, lim["lower"], lim["upper"])
    desired = builder.AddNamedSystem("desired_trajectory", DesiredTrajectory(trajectory))
    controller_plant, _ = make_arm_plant(config.controller)
    return plan, trajectory, plant, scene_graph, arm, lim, desired, controller_plant


def _add_plant(builder, config):
    plant, scene_graph, arm, _ = models.add_arm_and_scene(
        builder, mass_scale=config.plant.mass_scale, payload_kg=config.plant.payload_kg)
    plant.set_name("baxter")
    # The closed loop is the rigid-body model (1) with no contact: the block is welded
    # and the arm's own cylinders overlap at the joints, so every collision is filtered.
    everything = plant.CollectRegisteredGeometries(
        [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(everything))
    return plant, scene_graph, arm


def build_pick_and_place(config: ScenarioConfig, trajectory=None, game_solution=None,
                         meshcat=None, log=True, with_cost=True):
    """Build the Nash-controlled pick-and-place closed loop.

    trajectory: a SmoothJointTrajectory to track instead of the planned task (it is
    checked against the joint limits). game_solution: (game, solution) to reuse.
    meshcat: a pydrake Meshcat to visualise on (see diagrams.replay). with_cost=False
    leaves out the GameCost integrators (for linearising about an equilibrium where
    the error is not zero).
    """
    builder = DiagramBuilder()
    plan, trajectory, plant, scene_graph, arm, lim, desired, controller_plant = _scenario(
        builder, config, trajectory)
    game, solution = game_solution or solve_game(config)
    n = plant.num_velocities()
    alpha = config.alpha * np.eye(n)

    error = builder.AddNamedSystem("tracking_error", TrackingError(alpha))
    law = builder.AddNamedSystem("torque_law", NashTorqueLaw(
        controller_plant, game.N, lim["effort"] if config.saturate else None))
    cost = builder.AddNamedSystem("game_cost", GameCost(game.Q, game.R)) if with_cost else None
    schedule = None if isinstance(solution, an.NashSolution) else GainSchedule(solution)
    players = []
    for i in range(game.N):
        gain = solution.K[i] if schedule is None else schedule.player(i)
        players.append(builder.AddNamedSystem(f"player_{i + 1}", NashPlayer(gain)))

    state = plant.get_state_output_port(arm)
    builder.Connect(state, error.state)
    builder.Connect(state, law.state)
    builder.Connect(desired.q_desired, error.q_desired)
    builder.Connect(desired.v_desired, error.v_desired)
    builder.Connect(desired.vdot_desired, law.vdot_desired)
    if cost is not None:
        builder.Connect(error.e, cost.e)
    for i, player in enumerate(players):
        builder.Connect(error.e, player.e)
        builder.Connect(player.u, law.u[i])
        if cost is not None:
            builder.Connect(player.u, cost.u[i])
    builder.Connect(law.tau, plant.get_actuation_input_port(arm))

    loggers = {}
    if log:
        period = config.log_period
        loggers = dict(
            state=LogVectorOutput(state, builder, period),
            q_des=LogVectorOutput(desired.q_desired, builder, period),
            e=LogVectorOutput(error.e, builder, period),
            tau=LogVectorOutput(law.tau, builder, period),
            saturated=LogVectorOutput(law.saturated, builder, period),
        )
        if cost is not None:
            loggers["J"] = LogVectorOutput(cost.J, builder, period)
        for i, player in enumerate(players):
            loggers[f"u{i}"] = LogVectorOutput(player.u, builder, period)
        for name, lg in loggers.items():
            lg.set_name(f"log_{name}")
    extra = {}
    if meshcat is not None:
        from .replay import add_visualization
        extra = add_visualization(builder, scene_graph, meshcat, desired)
    diagram = builder.Build()
    diagram.set_name("nash_pick_and_place")
    x0 = initial_state(config, trajectory)
    q_des, v_des, _ = trajectory.eval(0.0)
    e1 = q_des - x0[:n]
    e0 = np.concatenate([e1, v_des - x0[n:] + alpha @ e1])      # eqs. (2)-(3) at t = 0
    return diagram, Handles(diagram=diagram, plant=plant, scene_graph=scene_graph, arm=arm,
                            controller_plant=controller_plant, desired=desired,
                            tracking_error=error, players=players, torque_law=law, cost=cost,
                            loggers=loggers, game=game, solution=solution,
                            trajectory=trajectory, plan=plan, config=config, x0=x0, e0=e0,
                            extra=extra)


def build_idc_reference(config: ScenarioConfig, kp, kd, trajectory=None):
    """The same scenario under Drake's InverseDynamicsController (kp, kd per joint)."""
    builder = DiagramBuilder()
    _, trajectory, plant, _, arm, _, desired, controller_plant = _scenario(
        builder, config, trajectory)
    n = plant.num_velocities()
    idc = builder.AddNamedSystem("inverse_dynamics_controller", InverseDynamicsController(
        controller_plant, kp=np.asarray(kp), ki=np.zeros(n), kd=np.asarray(kd),
        has_reference_acceleration=True))
    mux = builder.AddNamedSystem("desired_state", Multiplexer([n, n]))
    builder.Connect(desired.q_desired, mux.get_input_port(0))
    builder.Connect(desired.v_desired, mux.get_input_port(1))
    builder.Connect(mux.get_output_port(), idc.get_input_port_desired_state())
    builder.Connect(desired.vdot_desired, idc.get_input_port_desired_acceleration())
    builder.Connect(plant.get_state_output_port(arm), idc.get_input_port_estimated_state())
    builder.Connect(idc.get_output_port_control(), plant.get_actuation_input_port(arm))
    state_log = LogVectorOutput(plant.get_state_output_port(arm), builder, config.log_period)
    diagram = builder.Build()
    diagram.set_name("idc_pick_and_place")
    return diagram, plant, state_log, initial_state(config, trajectory)
