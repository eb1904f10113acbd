"""`baxter-nash robot`: the twin's arm and hardware slot as the robot, behind Baxter's
torque-mode interface, in one Drake Diagram talking LCM.

    command (LCM) ─► [TorqueInterface: torque / position / holding] ─► [twin] ─► arm
    suppress (LCM) ──┘         ▲ measured state         gravity_gate ─┘
    joint state (LCM) ◄── [JointStatePublisher, sensor rate] ◄── twin's sensors
                          stamped with the instant each state was read

The robot always compensates gravity with its own model (the twin's gravity_model,
gravity_model_error) unless the controller suppresses it, and always clips at the
effort limits, whatever the scenario's hardware says of those two; every other effect
is the scenario's twin, its command latency less the period its LCM inbox samples at.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass

import drake
import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput

from baxter_nash.systems import JointStatePublisher, LcmInbox, TorqueInterface, WallClock
from baxter_nash.systems.torque_interface import decode_command, decode_header

from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.loop.closed_loop import (actuate, add_hardware, check_trajectory,
                                                   initial_state, scenario_plan)
from baxter_nash.diagrams.hardware.twin import on_encoder_grid
from baxter_nash.diagrams.realtime.timing import add_wall_clock
from baxter_nash import models


def robot_hardware(scenario):
    """The scenario with the robot's own rules on: gravity compensation by the robot
    (switched by the controller's suppress messages) and the effort limits; and its
    command latency one control period shorter, the period its command inbox waits (the
    LCM's own delay then adds what the wire takes)."""
    hw = scenario.hardware
    hardware = dataclasses.replace(
        hw, gravity_compensation="robot", saturation=True,
        command_latency_s=max(0.0, hw.command_latency_s - hw.control_period))
    return dataclasses.replace(scenario, hardware=hardware)


def check_robot_scenario(scenario):
    """ConfigError naming the field when the scenario cannot be served as a robot."""
    hw = scenario.hardware
    if scenario.world.gripper_opening is not None:
        raise ConfigError(f"world: !{type(scenario.world).__name__} has a gripper, which the "
                          "robot interface carries no message for; use world: !Welded {}")
    if not hw.control_rate_hz:
        raise ConfigError("hardware.control_rate_hz: 0 is invalid for a robot; its torque "
                          "loop runs at a rate (Baxter: 1000)")
    if not hw.sensor_rate_hz:
        raise ConfigError("hardware.sensor_rate_hz: 0 is invalid for a robot; it publishes "
                          "its joint states at a rate (Baxter: up to 1000)")
    if not scenario.plant_config.time_step:
        raise ConfigError("plant_config.time_step: 0 is invalid for a robot in wall-clock "
                          "time; step the arm with its torque loop (the control period)")


def hold_gains(plant, arm, q, bandwidth_hz):
    """kp = M_kk w^2, kd = 2 M_kk w at posture q, w = 2 pi bandwidth (critically damped on
    each joint's own inertia): the robot's position hold."""
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, arm, q)
    idx = plant.GetVelocitiesFromArray(arm, np.arange(plant.num_velocities(), dtype=float))
    inertia = np.diag(plant.CalcMassMatrix(ctx))[idx.astype(int)]
    w = 2.0 * math.pi * bandwidth_hz
    return inertia * w * w, 2.0 * inertia * w


def lost_ticks(faults, period, duration, seed):
    """Per sensor tick, whether the robot loses that joint-state message (seeded); None
    without faults."""
    if not faults.any:
        return None
    ticks = int(math.ceil(duration / period)) + 2
    rng = np.random.default_rng([seed, 23])
    lost = rng.random(ticks) < faults.drop_fraction
    t = np.arange(ticks) * period
    lost |= (t >= faults.pause_at_s) & (t < faults.pause_at_s + faults.pause_for_s)
    return lost


@dataclass
class Robot:
    diagram: Diagram
    scenario: typing.Any
    plant: typing.Any
    arm: typing.Any
    interface: TorqueInterface
    hardware: typing.Any
    loggers: dict
    x0: np.ndarray
    lost: typing.Optional[np.ndarray]   # per sensor tick, None without faults
    wall_clock: typing.Any           # the WallClock's logger

    def set_initial_state(self, context):
        """The arm at rest at x0, holding its (measured) position."""
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        self.plant.SetPositionsAndVelocities(plant_context, self.arm, self.x0)
        self.hardware.set_rest_state(context, self.x0)
        n = self.x0.size // 2
        q = on_encoder_grid(self.x0[:n], self.scenario.hardware.encoder_ticks)
        self.interface.set_hold(self.interface.GetMyMutableContextFromRoot(context), q)



@dataclass
class StatePorts:
    """What the joint state reports (diagrams.hardware.messages gives the fields)."""

    measured: typing.Any
    torque_commanded: typing.Any
    torque_measured: typing.Any
    gravity: typing.Any
    position_commanded: typing.Any


def _add_state_publisher(builder, lcm, channel, n, period, lost, ports, age):
    """The joint-state stream: Drake's IiwaStatusSender and LcmPublisherSystem, or, with
    faults to inject (`lost` per tick), the JointStatePublisher that can lose messages.
    Each is stamped with the instant its state was measured (header.stamp, see
    diagrams.hardware.messages): a state published at t was read `age` s before
    (Hardware.latency_samples), so the stamp is the wall clock when sent less `age`."""
    clock = builder.AddNamedSystem("stamp_clock", WallClock(age))
    if lost is not None:
        publisher = builder.AddNamedSystem("joint_state_publisher", JointStatePublisher(
            lcm, channel, n, period, lost))
        for name in ("torque_commanded", "torque_measured", "gravity", "position_commanded"):
            builder.Connect(getattr(ports, name), getattr(publisher, name))
        builder.Connect(ports.measured, publisher.measured_state)
        builder.Connect(clock.GetOutputPort("epoch_time"), publisher.time_measured)
        return
    from pydrake.manipulation import IiwaStatusSender
    from pydrake.systems.lcm import LcmPublisherSystem
    sender = builder.AddNamedSystem("joint_state_sender", IiwaStatusSender(n))
    split = builder.AddNamedSystem("joint_state_parts", Demultiplexer([n, n]))
    builder.Connect(ports.measured, split.get_input_port())
    builder.Connect(split.get_output_port(0), sender.get_position_measured_input_port())
    builder.Connect(split.get_output_port(1), sender.get_velocity_estimated_input_port())
    builder.Connect(ports.position_commanded, sender.get_position_commanded_input_port())
    builder.Connect(ports.torque_commanded, sender.get_torque_commanded_input_port())
    builder.Connect(ports.torque_measured, sender.get_torque_measured_input_port())
    builder.Connect(ports.gravity, sender.get_torque_external_input_port())
    builder.Connect(clock.GetOutputPort("epoch_time"), sender.get_time_measured_input_port())
    publish = builder.AddNamedSystem("joint_state_lcm", LcmPublisherSystem.Make(
        channel, drake.lcmt_iiwa_status, lcm, publish_period=period, use_cpp_serializer=True))
    builder.Connect(sender.get_output_port(), publish.get_input_port())


def _subscribers(builder, lcm, channels, n, period):
    """The command and suppress inboxes, sampled every control period."""
    command = builder.AddNamedSystem("command_inbox", LcmInbox(
        lcm, channels.command, lambda data: decode_command(data, n), 2 + n, period))
    suppress = builder.AddNamedSystem("suppress_inbox", LcmInbox(
        lcm, channels.suppress_gravity, decode_header, 1, period))
    return command, suppress


def build_robot(scenario, lcm, duration):
    """The robot diagram of the scenario (see the module), serving for `duration` s."""
    scenario.validate()
    check_robot_scenario(scenario)
    robot_scenario = robot_hardware(scenario)
    hw, ri = robot_scenario.hardware, scenario.robot_interface
    plan = scenario_plan(scenario)
    builder = DiagramBuilder()
    parts = scenario.world.add_to(builder, robot_scenario, geometry=False)
    limits = models.arm_limits(parts.plant, parts.arm, scenario.arm_description)
    check_trajectory(plan.trajectory, limits["lower"], limits["upper"],
                     scenario.arm_description.short_names)
    x0 = initial_state(scenario, plan.trajectory)
    n = x0.size // 2
    hardware = add_hardware(builder, robot_scenario, parts, limits, x0, gravity_gate=True)
    kp, kd = hold_gains(parts.plant, parts.arm, x0[:n], ri.hold_bandwidth_hz)
    interface = builder.AddNamedSystem("torque_interface", TorqueInterface(
        n, hw.control_period, ri.command_timeout_s, ri.suppress_timeout_s, kp, kd, x0[:n]))
    command, suppress = _subscribers(builder, lcm, ri.channels, n, hw.control_period)
    builder.Connect(command.get_output_port(), interface.command)
    builder.Connect(suppress.get_output_port(), interface.suppress)
    builder.Connect(hardware.measured, interface.measured_state)
    twin = hardware.twin
    builder.Connect(interface.GetOutputPort("gravity_gate"), twin.GetInputPort("gravity_gate"))
    applied = actuate(builder, hardware, interface.GetOutputPort("torque"), parts)
    lost = lost_ticks(ri.state_faults, hw.sensor_period, duration, scenario.seed)
    _add_state_publisher(builder, lcm, ri.channels.state, n, hw.sensor_period,
                                     lost, StatePorts(
                                         measured=hardware.measured,
                                         torque_commanded=interface.GetOutputPort("torque"),
                                         torque_measured=applied,
                                         gravity=twin.GetOutputPort("robot_gravity"),
                                         position_commanded=interface.GetOutputPort(
                                             "position_commanded")),
                         hw.latency_samples()[0])
    state = parts.plant.get_state_output_port(parts.arm)
    loggers = {name: LogVectorOutput(port, builder, period) for name, port, period in (
        ("state", state, scenario.log_period), ("measured_state", hardware.measured,
                                                scenario.log_period),
        ("tau_applied", applied, scenario.log_period),
        ("mode", interface.GetOutputPort("mode"), hw.control_period))}
    wall_clock = add_wall_clock(builder, hw.control_period)
    diagram = builder.Build()
    diagram.set_name("baxter_robot")
    return Robot(diagram=diagram, scenario=scenario, plant=parts.plant, arm=parts.arm,
                 interface=interface, hardware=hardware,
                 loggers=loggers, x0=x0, lost=lost,
                 wall_clock=wall_clock)


@dataclass
class RobotRun:
    robot: Robot
    simulator: typing.Any
    clock: typing.Any
    events: list
    stopped_by: typing.Optional[str]


def _mode_events(robot, say):
    """A check, run between chunks, that records (and says) each change of the robot's
    mode (within a chunk, 10 ms, of when it happened; the mode's log has the instant)."""
    from baxter_nash.systems.torque_interface import HOLDING, MODE_NAMES
    events, last = [], [HOLDING]
    timeout = robot.scenario.robot_interface.command_timeout_s

    def check(root):
        mode, t_command = robot.interface.status(robot.interface.GetMyContextFromRoot(root))
        if mode == last[0]:
            return
        t = float(root.get_time())
        events.append(dict(time_s=t, mode=MODE_NAMES[mode], last_command_s=t_command))
        if mode == HOLDING:
            say(f"robot: no command for {timeout:g} s (the last at t = {t_command:.3f} s): "
                f"holding position from t = {t:.3f} s")
        else:
            say(f"robot: {MODE_NAMES[mode]} mode from t = {t:.3f} s")
        last[0] = mode
    return events, check


def run_robot(scenario, lcm, duration, stop, say=print):
    """Serve as the robot in wall-clock time for `duration` s (or until stop())."""
    from baxter_nash.diagrams.realtime.runner import make_simulator, run_realtime
    robot = build_robot(scenario, lcm, duration)
    sim = make_simulator(robot, scenario.seed)
    events, check = _mode_events(robot, say)
    say(f"robot: serving on {scenario.robot_interface.lcm_url} for {duration:g} s, holding "
        "its position until a command arrives")
    clock = run_realtime(sim, robot, duration, stop, check)
    return RobotRun(robot, sim, clock, events, stop.signal if stop() else None)
