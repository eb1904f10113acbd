"""The one closed-loop builder, with its controller, hardware and world slots.

    desired trajectory ──► [controller] ──► [hardware] ──► [world: plant, task] ──┐
            ▲                   ▲            (ideal: nothing)                      │
            │                   └─── measured state ◄── sensors ◄─────────────────┘
            └── plan (IK, cached)

The diagram keeps named subsystems and exports `state` (the arm's [q; v]), `desired`
([q_des; v_des; vdot_des]), `torque` (the controller's command) and `applied_torque`
(what reaches the arm). The controllers' model plants are owned by the diagram (Drake's
SharedPointerSystem).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, SharedPointerSystem

from baxter_nash import models
from baxter_nash.systems import DesiredTrajectory, SmoothJointTrajectory

from baxter_nash.diagrams.arm import arm_plant
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.controllers import ControllerInputs, ControllerOutputs
from baxter_nash.diagrams.hardware.twin import HardwareInputs, HardwarePorts
from baxter_nash.diagrams.loop.replay import Visualization, visualize
from baxter_nash.diagrams.loop.task import Plan, plan_pick_and_place
from baxter_nash.diagrams.scenario import Scenario
from baxter_nash.diagrams.world import WorldParts


@dataclass
class ClosedLoop:
    """A built closed loop and what was made to build it."""

    diagram: Diagram
    plant: MultibodyPlant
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
    hardware: HardwarePorts
    world_parts: WorldParts          # what scenario.world added: plant, arm, scene, gripper
    visualization: typing.Optional[Visualization] = None   # when recording a replay

    @property
    def n(self):
        """The arm's number of joints."""
        return self.plant.num_velocities(self.arm)

    def set_initial_state(self, context, x0=None):
        """The arm at x0 (default: the scenario's initial state), the world's own initial
        state (the contact world's fingers open) and the hardware's sensors at rest."""
        x0 = self.x0 if x0 is None else x0
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        self.plant.SetPositionsAndVelocities(plant_context, self.arm, x0)
        self.scenario.world.set_initial_state(self.world_parts, plant_context)
        self.hardware.set_rest_state(context, x0)


def check_trajectory(trajectory, lower, upper, names, dt=0.01):
    """ConfigError if the desired trajectory leaves the joint limits anywhere (`names`:
    the joints')."""
    times = np.arange(trajectory.start_time, trajectory.end_time + dt, dt)
    Q = trajectory.sample(times)[0]
    for k in range(Q.shape[1]):
        bad = np.nonzero((Q[:, k] < lower[k]) | (Q[:, k] > upper[k]))[0]
        if bad.size:
            i = bad[0]
            raise ConfigError(
                f"trajectory: joint {names[k]} reaches {Q[i, k]:.4f} rad at "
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


def add_desired(builder, trajectory):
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


def controller_model_plant(scenario, gravity=True, damping=True):
    """A standalone plant of the scenario's controller model (with the world's gripper
    carried as one body): what a controller's `design(model, ...)` is asked with."""
    config = scenario.controller_model if damping else dataclasses.replace(
        scenario.controller_model, damping_scale=0.0)
    return arm_plant(config, scenario.seed, gravity=gravity,
                     gripper_opening=scenario.world.gripper_opening,
                     description=scenario.arm_description)[0]


def controller_models(builder, scenario):
    def make(gravity=True, damping=True):
        plant = controller_model_plant(scenario, gravity, damping)
        SharedPointerSystem.AddToBuilder(builder, plant)     # the diagram owns it
        return plant
    with_gravity = make()
    return _Models(make(gravity=False) if scenario.hardware.gravity_by_robot else with_gravity,
                   with_gravity, make)


def controller_inputs(scenario, desired, state, trajectory, arm_models, limits, x0):
    hw = scenario.hardware
    age, command = hw.latency_samples()
    return ControllerInputs(
        state=state, desired=desired.stacked, q_desired=desired.q, v_desired=desired.v,
        vdot_desired=desired.vdot, trajectory=trajectory, model=arm_models.model,
        model_with_gravity=arm_models.with_gravity, make_model=arm_models.make,
        effort_limits=limits["effort"], gravity_by_hardware=hw.gravity_by_robot,
        control_period=hw.control_period, measurement_age=age, command_latency=command,
        initial_state=x0, duration=scenario.duration, arm=scenario.arm_description)


PLAN_CHECK_DT = 0.01           # s between the plan's clearance checks


def plan_inputs(scenario):
    """The arguments of plan_pick_and_place for the scenario's world and arm (the contact
    world grasps at the gripper's grasp point and dwells for the fingers)."""
    arm = scenario.arm_description
    return (*scenario.world.plan_inputs(scenario.trajectory_duration, arm), PLAN_CHECK_DT, arm)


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


def check_gravity(scenario, outputs):
    if scenario.hardware.gravity_by_robot and outputs.includes_gravity:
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


def add_hardware(builder, scenario, parts, limits, x0, gravity_gate=False):
    """The scenario's hardware slot on the world's arm (gravity_gate: the twin takes an
    input switching the robot's gravity compensation, as the robot process needs)."""
    return scenario.hardware.add_to(builder, HardwareInputs(
        plant=parts.plant, arm=parts.arm, true_arm=scenario.plant,
        effort_limits=limits["effort"], x0=x0, seed=scenario.seed,
        plant_step=scenario.plant_config.time_step,
        joint_names=scenario.arm_description.short_names,
        gripper_opening=scenario.world.gripper_opening, gravity_gate=gravity_gate,
        description=scenario.arm_description))


def actuate(builder, hardware, command, parts):
    """The command through the hardware to the arm's actuation; the applied torque."""
    if hardware.command is not None:
        builder.Connect(command, hardware.command)
    applied = hardware.actuation if hardware.actuation is not None else command
    builder.Connect(applied, parts.plant.get_actuation_input_port(parts.arm))
    return applied


def build_closed_loop(scenario: Scenario, trajectory=None, meshcat=None, log=True, plan=None):
    """Build the scenario's closed loop (see the module docstring).

    trajectory: a SmoothJointTrajectory to track instead of the planned task (checked
    against the joint limits; the contact world's grasp needs the plan). meshcat: a
    pydrake Meshcat to record on (see loop.replay). log: add the loggers (off for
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
    world = scenario.world
    parts = world.add_to(builder, scenario)
    arm = scenario.arm_description
    limits = models.arm_limits(parts.plant, parts.arm, arm)
    check_trajectory(trajectory, limits["lower"], limits["upper"], arm.short_names)
    desired = add_desired(builder, trajectory)
    arm_models = controller_models(builder, scenario)
    state = parts.plant.get_state_output_port(parts.arm)
    x0 = initial_state(scenario, trajectory)
    hardware = add_hardware(builder, scenario, parts, limits, x0)
    inputs = controller_inputs(scenario, desired, hardware.measured, trajectory, arm_models,
                                limits, x0)
    outputs = scenario.controller.add_to(builder, inputs)
    check_gravity(scenario, outputs)
    command = world.command_with_task(builder, outputs.torque, state, arm_models.with_gravity,
                                      plan, arm)
    applied = actuate(builder, hardware, command, parts)
    logs = {"state": state, "tau": outputs.torque, **outputs.logs, **hardware.logs,
            **world.add_task(builder, parts, plan, scenario.plant_config.time_step)}
    for name, port in (("state", state), ("desired", desired.stacked),
                       ("torque", outputs.torque), ("applied_torque", applied)):
        builder.ExportOutput(port, name)
    loggers = _add_loggers(builder, scenario.log_period, logs) if log else {}
    visualization = None
    if meshcat is not None:
        visualization = visualize(builder, parts, meshcat, desired.q)
    diagram = builder.Build()
    diagram.set_name(f"{type(scenario.controller).__name__.lower()}_pick_and_place")
    return ClosedLoop(diagram=diagram, plant=parts.plant, arm=parts.arm,
                      controller_model=arm_models.model,
                      controller_model_with_gravity=arm_models.with_gravity,
                      controller=outputs, loggers=loggers, trajectory=trajectory, plan=plan,
                      scenario=scenario, x0=x0, limits=limits, hardware=hardware,
                      visualization=visualization, world_parts=parts)
