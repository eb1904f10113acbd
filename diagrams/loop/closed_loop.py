"""The one closed-loop builder, with a controller slot and a hardware slot.

    desired trajectory ──► [controller slot] ──► [hardware slot] ──► plant ──┐
            ▲                    ▲                                          │
            │                    └───────── measured state ◄────────────────┘
            └── plan (IK, cached)

The diagram keeps named subsystems and exports `state` (the arm's [q; v]), `desired`
([q_des; v_des; vdot_des]), `torque` (the controller's command) and `applied_torque`
(what reaches the arm).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput

from baxter_nash import models
from baxter_nash.systems import DesiredTrajectory, SmoothJointTrajectory

from baxter_nash.diagrams.controllers import ControllerInputs, ControllerOutputs
from baxter_nash.diagrams.loop.replay import Visualization, add_visualization
from baxter_nash.diagrams.scenario import Scenario
from baxter_nash.diagrams.loop.task import Plan, plan_pick_and_place
from baxter_nash.diagrams.hardware.twin import Sensing, add_command_path, add_friction, add_sensing
from baxter_nash.diagrams.world import contact
from baxter_nash.diagrams.world.welded import World, add_welded_world, arm_plant
from baxter_nash.diagrams.config.yaml_schema import ConfigError


@dataclass
class ClosedLoop:
    """A built closed loop and what was made to build it."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    arm: ModelInstanceIndex
    controller_model: MultibodyPlant
    controller_model_with_gravity: MultibodyPlant
    controller: ControllerOutputs
    loggers: dict                    # name -> VectorLogSink
    trajectory: SmoothJointTrajectory
    plan: typing.Optional[Plan]
    scenario: Scenario
    x0: np.ndarray
    limits: dict                     # the simulated arm's, models.arm_limits
    sensing: Sensing
    world: World
    visualization: typing.Optional[Visualization] = None   # when recording a replay

    @property
    def n(self):
        """The arm's number of joints."""
        return self.plant.num_velocities(self.arm)


def check_trajectory(trajectory, lower, upper, dt=0.01):
    """ConfigError if the desired trajectory leaves the joint limits anywhere."""
    times = np.arange(trajectory.start_time, trajectory.end_time + dt, dt)
    Q = trajectory.sample(times)[0]
    for k in range(Q.shape[1]):
        bad = np.nonzero((Q[:, k] < lower[k]) | (Q[:, k] > upper[k]))[0]
        if bad.size:
            i = bad[0]
            raise ConfigError(
                f"trajectory: joint {models.ARM.short_names[k]} reaches {Q[i, k]:.4f} rad at "
                f"t = {times[i]:.2f} s, outside its limits [{lower[k]:.4f}, {upper[k]:.4f}]; "
                "plan the waypoints inside the limits")


def initial_state(scenario, trajectory):
    """q(0) = q_des(0) + initial_error * U(0,1)^n (seeded), v(0) = 0, as in the paper."""
    rng = np.random.default_rng(scenario.seed)
    q_des = trajectory.eval(0.0)[0]
    q0 = q_des + scenario.initial_error * rng.uniform(0.0, 1.0, size=q_des.shape)
    return np.concatenate([q0, np.zeros_like(q0)])


@dataclass
class _Desired:
    stacked: OutputPort
    q: OutputPort
    v: OutputPort
    vdot: OutputPort


def _add_desired(builder, trajectory):
    source = builder.AddNamedSystem("desired_trajectory", DesiredTrajectory(trajectory))
    n = trajectory.n
    split = builder.AddNamedSystem("desired_parts", Demultiplexer([n, n, n]))
    builder.Connect(source.desired, split.get_input_port())
    return _Desired(source.desired, *(split.get_output_port(i) for i in range(3)))


@dataclass
class _Models:
    """The controller's models of the arm (and how to make more of them)."""

    model: MultibodyPlant             # gravity off when the robot adds its own
    with_gravity: MultibodyPlant
    make: typing.Callable             # (gravity=True, damping=True) -> MultibodyPlant


def _controller_models(scenario):
    opening = contact.carry_opening() if scenario.world == "contact" else None
    hw = scenario.hardware

    def make(gravity=True, damping=True):
        config = scenario.controller_model if damping else dataclasses.replace(
            scenario.controller_model, damping_scale=0.0)
        return arm_plant(config, scenario.seed, gravity=gravity, gripper_opening=opening)[0]
    with_gravity = make()
    return _Models(make(gravity=False) if hw and hw.gravity_by_robot else with_gravity,
                   with_gravity, make)


def _controller_inputs(scenario, desired, state, trajectory, models_, limits, x0):
    hw = scenario.hardware
    age, command = hw.latency_samples() if hw else (0.0, 0.0)
    return ControllerInputs(
        state=state, desired=desired.stacked, q_desired=desired.q, v_desired=desired.v,
        vdot_desired=desired.vdot, trajectory=trajectory, model=models_.model,
        model_with_gravity=models_.with_gravity, make_model=models_.make,
        effort_limits=limits["effort"], gravity_by_hardware=bool(hw and hw.gravity_by_robot),
        control_period=hw.control_period if hw else 0.0, measurement_age=age,
        command_latency=command, initial_state=x0, duration=scenario.duration)


def plan_inputs(scenario):
    """The arguments of plan_pick_and_place for the scenario's world (the contact world
    grasps at the gripper's grasp point and dwells for the fingers)."""
    if scenario.world == "contact":
        g = scenario.grasp
        return (float(scenario.trajectory_duration), models.GRIPPER.tcp_offset,
                float(g.dwell_s), float(g.hold_after_lift_s))
    return (float(scenario.trajectory_duration),)


def scenario_plan(scenario):
    """The planned task for the scenario's world (see plan_inputs); ConfigError when the
    joints' speed limits make it longer than the scenario's trajectory_duration."""
    plan = plan_pick_and_place(*plan_inputs(scenario))
    actual = plan.trajectory.end_time
    if actual > scenario.trajectory_duration * (1 + 1e-9):
        raise ConfigError(
            f"trajectory_duration: {scenario.trajectory_duration:g} s is shorter than the joint "
            f"speed limits allow: the task takes at least {actual:.4g} s at half of them; give "
            f"at least {math.ceil(actual * 10) / 10:g}")
    return plan


def _check_gravity(scenario, outputs):
    hw = scenario.hardware
    if hw is not None and hw.gravity_by_robot and outputs.includes_gravity:
        raise ConfigError(
            f"hardware.gravity_compensation: 'robot' adds g(q) to every command, and the "
            f"controller {type(scenario.controller).__name__}'s torque includes g(q) too "
            "(double compensation: the arm would fly up); leave g out of the controller, or "
            "set hardware.gravity_compensation: suppressed")


def _add_loggers(builder, period, ports):
    loggers = {}
    for name, port in ports.items():
        loggers[name] = LogVectorOutput(port, builder, period)
        loggers[name].set_name(f"log_{name}")
    return loggers


@dataclass
class _ArmSide:
    """What the builder adds between the controller and the arm, and what it logs."""

    applied: OutputPort
    logs: dict


def _add_arm_side(builder, scenario, world, outputs, sensing, limits, x0, plan, models_):
    hw, n = scenario.hardware, world.plant.num_velocities(world.arm)
    state = world.plant.get_state_output_port(world.arm)
    command = outputs.torque
    if scenario.world == "contact" and scenario.grasp.payload_known and plan is not None:
        command = contact.add_known_payload(builder, command, state, models_.with_gravity, plan)
    path = add_command_path(builder, hw, command, state, scenario.plant, limits["effort"],
                            scenario.seed, scenario.plant_config.time_step,
                            contact.carry_opening() if scenario.world == "contact" else None)
    builder.Connect(path.applied, world.plant.get_actuation_input_port(world.arm))
    friction = add_friction(builder, hw, state, world.plant, world.arm,
                            scenario.plant_config.time_step, models.ARM.short_names, x0[:n])
    logs = {"state": state, "tau": outputs.torque, **outputs.logs}
    optional = (("measured_state", sensing.measured, state), ("tau_held", path.held, command),
                ("tau_demanded", path.demanded, path.held),
                ("tau_applied", path.applied, path.demanded))
    logs.update({name: port for name, port, same in optional if port is not same})
    if friction is not None:
        logs["tau_friction"] = friction
    if scenario.world == "contact" and plan is not None:
        contact.add_gripper_driver(builder, world, plan, scenario.grasp.finger_force_n)
        record = contact.add_contact_monitor(builder, world, scenario.plant_config.time_step)
        logs.update(contact.contact_log_ports(world, record))
    return _ArmSide(path.applied, logs)


def _add_world(builder, scenario):
    if scenario.world == "contact":
        return contact.add_contact_world(builder, scenario)
    return add_welded_world(builder, scenario)


def build_closed_loop(scenario: Scenario, trajectory=None, meshcat=None, log=True, plan=None):
    """Build the scenario's closed loop (see the module docstring).

    trajectory: a SmoothJointTrajectory to track instead of the planned task (checked
    against the joint limits; the contact world's grasp needs the plan). meshcat: a
    pydrake Meshcat to record on (see diagrams.replay). log: add the loggers (off for
    linearisation). plan: the scenario's `scenario_plan`, when the caller has it (a
    campaign plans once for all its runs).
    """
    scenario.validate()
    if trajectory is not None and plan is not None:
        raise ValueError("build_closed_loop: give a trajectory or a plan, not both")
    if plan is None and trajectory is None:
        plan = scenario_plan(scenario)
    trajectory = plan.trajectory if plan is not None else trajectory
    builder = DiagramBuilder()
    world = _add_world(builder, scenario)
    limits = models.arm_limits(world.plant, world.arm)
    check_trajectory(trajectory, limits["lower"], limits["upper"])
    desired = _add_desired(builder, trajectory)
    models_ = _controller_models(scenario)
    state = world.plant.get_state_output_port(world.arm)
    x0 = initial_state(scenario, trajectory)
    n = world.plant.num_velocities(world.arm)
    sensing = add_sensing(builder, scenario.hardware, state, n, x0[:n])
    inputs = _controller_inputs(scenario, desired, sensing.measured, trajectory, models_,
                                limits, x0)
    outputs = scenario.controller.add_to(builder, inputs)
    _check_gravity(scenario, outputs)
    side = _add_arm_side(builder, scenario, world, outputs, sensing, limits, x0, plan, models_)
    for name, port in (("state", state), ("desired", desired.stacked),
                       ("torque", outputs.torque), ("applied_torque", side.applied)):
        builder.ExportOutput(port, name)
    loggers = _add_loggers(builder, scenario.log_period, side.logs) if log else {}
    visualization = None
    if meshcat is not None:
        visualization = add_visualization(builder, world, meshcat, desired.q)
    diagram = builder.Build()
    diagram.set_name(f"{type(scenario.controller).__name__.lower()}_pick_and_place")
    return ClosedLoop(diagram=diagram, plant=world.plant, scene_graph=world.scene_graph,
                      arm=world.arm, controller_model=models_.model,
                      controller_model_with_gravity=models_.with_gravity, controller=outputs,
                      loggers=loggers, trajectory=trajectory, plan=plan, scenario=scenario,
                      x0=x0, limits=limits, sensing=sensing, visualization=visualization,
                      world=world)
