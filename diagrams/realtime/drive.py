"""`baxter-nash drive`: the scenario's controller in a Drake Diagram whose inputs and
outputs are LCM messages, behind the CommandGuard (watchdog, guards, torque rate).

    joint state (LCM) ─► [IiwaStatusReceiver] ─► [q; v] ─► [controller] ─► [CommandGuard]
    desired trajectory ─────────────────────────────────────┘        ├─► command (LCM)
                                                                     └─► suppress (LCM)

The drive starts where the robot is: it waits for the first joint state, and starts
the task at t = 0 when the robot is within the scenario's initial_error of the start,
else at the earliest time of the trajectory nearest to where the robot is (a restarted
controller picks the task up there, rather than pulling the arm back to the start).
"""

from __future__ import annotations

import time
import typing
from dataclasses import dataclass

import drake
import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmPublisherSystem
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput

from baxter_nash import models
from baxter_nash.systems import CommandGuard, LcmInbox

from baxter_nash.diagrams.arm import arm_plant
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.loop.closed_loop import (add_desired, check_gravity,
                                                   controller_inputs, controller_models,
                                                   scenario_plan)
from baxter_nash.diagrams.realtime.robot import check_robot_scenario
from baxter_nash.diagrams.realtime.timing import add_wall_clock


class NoRobot(ConfigError):
    """No joint state arrived within robot_interface.wait_for_robot_s."""


@dataclass
class FirstState:
    utime: int
    q: np.ndarray
    v: np.ndarray
    data: bytes                      # the message as received


class StateWaiter:
    """One subscription to the joint states that keeps the newest message's bytes (DrakeLcm
    cannot unsubscribe, so it is made once and costs one assignment a message after)."""

    def __init__(self, lcm, channel):
        self.lcm, self.channel, self._data = lcm, channel, None
        lcm.Subscribe(channel, self._receive)

    def _receive(self, data):
        self._data = data

    def wait(self, n, timeout_s, pump=None):
        """The next joint state of n joints (NoRobot after timeout_s of wall-clock time);
        pump: called between polls (a robot in the same process, advanced a step)."""
        self._data = None
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if pump is not None:
                pump()
            self.lcm.HandleSubscriptions(0 if pump else 50)
            if self._data is not None:
                msg = drake.lcmt_iiwa_status.decode(self._data)
                if msg.num_joints == n:
                    return FirstState(msg.utime, np.array(msg.joint_position_measured),
                                      np.array(msg.joint_velocity_estimated), self._data)
                self._data = None
        raise NoRobot(f"robot_interface.wait_for_robot_s: no joint state on channel "
                      f"{self.channel!r} within {timeout_s:g} s; start `baxter-nash robot` "
                      "with the same robot_interface.lcm_url first")


def wait_for_state(lcm, channel, n, timeout_s, pump=None):
    """The first joint state on `channel` (StateWaiter.wait)."""
    return StateWaiter(lcm, channel).wait(n, timeout_s, pump)


def start_time(trajectory, q, initial_error, dt=0.01):
    """Where the task starts for a robot at q: 0 within initial_error (max over joints)
    of the start, else the earliest time of the trajectory nearest to q."""
    if np.max(np.abs(q - trajectory.eval(0.0)[0])) <= initial_error + 1e-9:
        return 0.0
    times = np.arange(trajectory.start_time, trajectory.end_time + dt, dt)
    Q = trajectory.sample(times)[0]
    distance = np.max(np.abs(Q - q[None, :]), axis=1)
    return float(times[int(np.argmin(distance))])


@dataclass
class Drive:
    diagram: Diagram
    scenario: typing.Any
    guard: CommandGuard
    controller: typing.Any
    trajectory: typing.Any
    loggers: dict
    start: float
    first: FirstState
    limits: dict
    wall_clock: typing.Any           # the WallClock's logger
    inbox: typing.Any                # the joint-state LcmInbox

    def set_initial_state(self, context):
        self.guard.set_hold(self.guard.GetMyMutableContextFromRoot(context), self.first.q)
        self.inbox.set_message(self.inbox.GetMyMutableContextFromRoot(context), self.first.data)
        context.SetTime(self.start)



def decode_state(data):
    """A joint state's bytes as [stamp (s); q; v]."""
    msg = drake.lcmt_iiwa_status.decode(data)
    return np.concatenate([[msg.utime * 1e-6], msg.joint_position_measured,
                           msg.joint_velocity_estimated])


def _add_state(builder, lcm, channel, n, period):
    """The joint-state inbox and its parts: (inbox, [q; v] port, stamp port)."""
    inbox = builder.AddNamedSystem("joint_state_inbox", LcmInbox(
        lcm, channel, decode_state, 1 + 2 * n, period))
    split = builder.AddNamedSystem("measured_state", Demultiplexer([1, 2 * n]))
    builder.Connect(inbox.get_output_port(), split.get_input_port())
    return inbox, split.get_output_port(1), split.get_output_port(0)


def _add_guard(builder, scenario, limits, torque, state, stamp):
    hw, ri = scenario.hardware, scenario.robot_interface
    guard = builder.AddNamedSystem("command_guard", CommandGuard(
        hw.control_period, limits["lower"], limits["upper"],
        ri.speed_limit_scale * limits["velocity"], limits["effort"],
        ri.joint_limit_margin_rad, ri.state_timeout_s, ri.torque_rate_limit_nm_s))
    builder.Connect(torque, guard.torque)
    builder.Connect(state, guard.state)
    builder.Connect(stamp, guard.time_measured)
    return guard


def _add_publishers(builder, lcm, scenario, guard):
    hw, ri = scenario.hardware, scenario.robot_interface
    command = builder.AddNamedSystem("command_publisher", LcmPublisherSystem.Make(
        ri.channels.command, drake.lcmt_iiwa_command, lcm, publish_period=hw.control_period))
    builder.Connect(guard.GetOutputPort("command"), command.get_input_port())
    if not hw.gravity_by_robot:
        suppress = builder.AddNamedSystem("suppress_publisher", LcmPublisherSystem.Make(
            ri.channels.suppress_gravity, drake.lcmt_header, lcm,
            publish_period=1.0 / ri.suppress_rate_hz))
        builder.Connect(guard.GetOutputPort("suppress"), suppress.get_input_port())


def build_drive(scenario, lcm, first: FirstState):
    """The drive diagram of the scenario for a robot whose first joint state is `first`."""
    check_robot_scenario(scenario)
    hw, ri = scenario.hardware, scenario.robot_interface
    plan = scenario_plan(scenario)
    trajectory = plan.trajectory
    builder = DiagramBuilder()
    n = first.q.size
    inbox, state, stamp = _add_state(builder, lcm, ri.channels.state, n, hw.control_period)
    desired = add_desired(builder, trajectory)
    arm_models = controller_models(builder, scenario)
    arm = scenario.arm_description
    limits = models.arm_limits(*arm_plant(scenario.controller_model, description=arm), arm)
    x0 = np.concatenate([first.q, first.v])
    inputs = controller_inputs(scenario, desired, state, trajectory, arm_models, limits, x0)
    outputs = scenario.controller.add_to(builder, inputs)
    check_gravity(scenario, outputs)
    guard = _add_guard(builder, scenario, limits, outputs.torque, state, stamp)
    _add_publishers(builder, lcm, scenario, guard)
    logs = {"state": (state, scenario.log_period), "desired": (desired.stacked,
                                                               scenario.log_period),
            "tau": (outputs.torque, scenario.log_period),
            "tau_sent": (guard.GetOutputPort("torque_sent"), hw.control_period),
            "mode": (guard.GetOutputPort("mode"), hw.control_period),
            "message_age": (guard.GetOutputPort("message_age"), hw.control_period),
            "stamp": (stamp, hw.control_period),
            **{k: (p, scenario.log_period) for k, p in outputs.logs.items()}}
    loggers = {name: LogVectorOutput(port, builder, period) for name, (port, period)
               in logs.items()}
    wall_clock = add_wall_clock(builder, hw.control_period)
    diagram = builder.Build()
    diagram.set_name(f"{type(scenario.controller).__name__.lower()}_drive")
    start = start_time(trajectory, first.q, scenario.initial_error)
    return Drive(diagram=diagram, scenario=scenario, guard=guard, controller=outputs,
                 trajectory=trajectory, loggers=loggers, start=start, first=first,
                 limits=limits, wall_clock=wall_clock, inbox=inbox)



@dataclass
class DriveRun:
    drive: Drive
    simulator: typing.Any
    clock: typing.Any
    stopped_by: typing.Optional[str]
    last_q: np.ndarray


def send_hold(lcm, channel, q, times=3):
    """A POSITION_MODE command at q, sent a few times (the process is about to stop)."""
    from baxter_nash.diagrams.hardware.messages import position_command
    for _ in range(times):
        lcm.Publish(channel=channel, buffer=position_command(time.time() * 1e6, q).encode())
        time.sleep(0.001)


def run_drive(scenario, lcm, stop, say=print):
    """Wait for the robot, then drive the task in wall-clock time to the scenario's
    duration (or until stop()); a hold command is sent at the end either way."""
    from baxter_nash.diagrams.realtime.runner import make_simulator, run_realtime
    ri = scenario.robot_interface
    waiter = StateWaiter(lcm, ri.channels.state)
    first = waiter.wait(scenario.n_joints, ri.wait_for_robot_s)
    drive = build_drive(scenario, lcm, first)
    if drive.start >= scenario.duration:
        raise ConfigError(f"duration: {scenario.duration:g} s is not after the task time the "
                          f"robot is at ({drive.start:.2f} s); give a longer duration")
    say(f"drive: the robot is at t = {drive.start:.2f} s of the task; driving to "
        f"{scenario.duration:g} s")
    drive.first = waiter.wait(scenario.n_joints, ri.wait_for_robot_s)  # fresh: building took a while
    sim = make_simulator(drive, scenario.seed)
    clock = run_realtime(sim, drive, scenario.duration, stop)
    message = drive.inbox.get_output_port().Eval(
        drive.inbox.GetMyContextFromRoot(sim.get_context()))
    q = message[1:1 + scenario.n_joints]
    send_hold(lcm, ri.channels.command, q)
    return DriveRun(drive, sim, clock, stop.signal if stop() else None, q)
