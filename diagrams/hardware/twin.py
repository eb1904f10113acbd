"""The twin: the hardware slot's effects as one Drake Diagram between the controller and
the arm, with named ports, as Drake's simulated iiwa driver is.

    Twin ports:  command (n), arm_state ([q; v] of the arm, 2n)
                 -> actuation (n), measured_state ([q_meas; v_est], 2n),
                    generalized_force (joint friction on the plant's velocities, when on),
                    and for the logs command_held, command_demanded, friction_torque.

    command ─► [hold / latency] ─► [+ g(q), robot's model] ─► [Saturation] ─► [SEA lag] ─► arm
    arm ─► [friction] ─► applied generalized force
    arm ─► [backlash] ─► [encoders] ─► [+ noise] ─► [sample] ─┬─► q_meas ─┬─► [latency] ─► controller
                                                    └─► [d/dt, low-pass] ─► v_est ─┘

Each effect is one Drake system (ZeroOrderHold, DiscreteTimeDelay, InverseDynamics in
gravity-compensation mode with an Adder, Saturation, FirstOrderLowPassFilter or its
exact discretisation, RotaryEncoders, RandomSource, DiscreteDerivative), or, where Drake
has none, this project's JointFriction (a LeafSystem) and Backlash (a diagram of Drake
primitives); each is added only when its field is on.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.framework import InputPort, OutputPort
from pydrake.systems.primitives import (Adder, Demultiplexer, DiscreteDerivative,
                                        DiscreteTimeDelay, FirstOrderLowPassFilter, Gain,
                                        LinearSystem, MatrixGain, Multiplexer, RandomSource,
                                        Saturation,
                                        ZeroOrderHold)
from pydrake.systems.sensors import RotaryEncoders

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import PassThrough, SharedPointerSystem

from pydrake.systems.controllers import InverseDynamics

from baxter_nash import models
from baxter_nash.systems import Backlash, Gate, JointFriction

from baxter_nash.diagrams.arm import TRUE_ARM_STREAM, ArmDeviation, arm_plant
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.controllers.gravity import add_plus_gravity


@dataclass
class CommandPath:
    """held: the command as the joints receive it (after hold and latency); demanded:
    plus the robot's gravity compensation; applied: what reaches the plant."""

    held: OutputPort
    demanded: OutputPort
    applied: OutputPort


def _steps(duration, period):
    return int(round(duration / period)) if period else 0


def delay_stage(h, m, n):
    """A discrete stage that delays a signal sampled every h by m periods, or None.

    Drake updates every discrete state of an instant from the values before it, so each
    discrete system in a chain adds a period: a ZeroOrderHold one, a DiscreteTimeDelay
    of j steps j + 1 (tests/test_twin.py measures the delays)."""
    if m == 0:
        return None
    return ZeroOrderHold(h, n) if m == 1 else DiscreteTimeDelay(h, m - 1, n)


def command_hold(h, m, n, plant_step):
    """The system that holds a command sampled every h and delays it m periods, or None.

    A continuous plant needs the hold, a ZeroOrderHold (no delay: it holds over the
    period what it samples at its start), or a DiscreteTimeDelay of m steps. A discrete
    plant stepping at h samples its input itself, so m periods are a `delay_stage`."""
    if not plant_step:
        return ZeroOrderHold(h, n) if m == 0 else DiscreteTimeDelay(h, m, n)
    return delay_stage(h, m, n)


def add_command_hold(builder, hardware, command, plant_step):
    """The controller sampled at the control rate, its command held and delayed."""
    h = hardware.control_period
    if not h:
        return command
    system = command_hold(h, _steps(hardware.command_latency_s, h), command.size(), plant_step)
    if system is None:
        return command
    hold = builder.AddNamedSystem("command_hold", system)
    builder.Connect(command, hold.get_input_port())
    return hold.get_output_port()


def robot_gravity_model(hardware, true_arm: ArmDeviation):
    """The model the robot computes its gravity compensation from."""
    base = true_arm if hardware.gravity_model == "calibrated" else ArmDeviation()
    return ArmDeviation(mass_scale=base.mass_scale * (1.0 + hardware.gravity_model_error),
                    payload_kg=base.payload_kg * (1.0 + hardware.gravity_model_error),
                    link_perturbation=base.link_perturbation, damping_scale=base.damping_scale)


def add_robot_gravity_compensation(builder, hardware, command, state, true_arm, seed,
                                   gripper_opening=None, gate=None, description=None):
    """command + g(q), g from the robot's own model (Drake's InverseDynamics in
    gravity-compensation mode and an Adder, as Drake's simulated iiwa driver does); the
    robot knows its gripper, not what the gripper holds. gate: an input port that
    switches g off (0) or on (1), or None (always on)."""
    model = robot_gravity_model(hardware, true_arm)
    stream = TRUE_ARM_STREAM if hardware.gravity_model == "calibrated" else 0
    plant, _ = arm_plant(model, seed, stream, gripper_opening=gripper_opening,
                         description=description or models.BAXTER)
    SharedPointerSystem.AddToBuilder(builder, plant)     # InverseDynamics keeps a reference
    if gate is None:
        return add_plus_gravity(builder, plant, state, command, "robot_gravity_compensation",
                                "robot_command")
    gravity = builder.AddNamedSystem("robot_gravity_compensation", InverseDynamics(
        plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    builder.Connect(state, gravity.get_input_port_estimated_state())
    switch = builder.AddNamedSystem("robot_gravity_switch", Gate(command.size()))
    builder.Connect(gravity.get_output_port_generalized_force(), switch.signal)
    builder.ExportOutput(gravity.get_output_port_generalized_force(), "robot_gravity")
    builder.Connect(gate, switch.gate)
    total = builder.AddNamedSystem("robot_command", Adder(2, command.size()))
    builder.Connect(command, total.get_input_port(0))
    builder.Connect(switch.get_output_port(), total.get_input_port(1))
    return total.get_output_port()


def torque_lag(bandwidth_hz, n, plant_step):
    """The series-elastic actuators' torque tracking, a first-order lag: continuous, or
    for a discrete plant its exact discretisation, whose output is the lag's mean over
    the step (the torque impulse the step receives)."""
    T = 1.0 / (2.0 * math.pi * bandwidth_hz)
    if not plant_step:
        return FirstOrderLowPassFilter(T, n)
    a = math.exp(-plant_step / T)
    c = (T / plant_step) * (1.0 - a)
    I = np.eye(n)
    return LinearSystem(a * I, (1.0 - a) * I, c * I, (1.0 - c) * I, plant_step)


def add_command_path(builder, hardware, command, state, true_arm, effort_limits, seed,
                     plant_step, gripper_opening=None, gate=None, description=None):
    """The hardware's way from the controller's command to the arm's actuation (gate: the
    output port switching the robot's gravity compensation, or None)."""
    held = add_command_hold(builder, hardware, command, plant_step)
    demanded = held
    if hardware.gravity_by_robot:
        demanded = add_robot_gravity_compensation(builder, hardware, held, state, true_arm,
                                                  seed, gripper_opening, gate, description)
    applied = demanded
    if hardware.saturation:
        clip = builder.AddNamedSystem("effort_limits", Saturation(-effort_limits, effort_limits))
        builder.Connect(applied, clip.get_input_port())
        applied = clip.get_output_port()
    if hardware.torque_bandwidth_hz:
        lag = builder.AddNamedSystem("actuator_torque_lag", torque_lag(
            hardware.torque_bandwidth_hz, effort_limits.size, plant_step))
        builder.Connect(applied, lag.get_input_port())
        applied = lag.get_output_port()
    return CommandPath(held=held, demanded=demanded, applied=applied)


def _arm_velocity_indices(plant, arm):
    """The arm's velocities' places in the plant's velocity vector."""
    return plant.GetVelocitiesFromArray(arm, np.arange(plant.num_velocities(), dtype=float)
                                        ).astype(int)


def check_friction_step(coulomb, viscous, smoothing, plant, arm, plant_step, names, q):
    """ConfigError when a discrete plant would step the friction unstably: it is applied
    from the state at the start of each step, an explicit Euler step of slope
    (f_c / v_s + b) / M_kk (at posture q), stable only below 2 / step."""
    if not plant_step:
        return
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, arm, q)
    idx = _arm_velocity_indices(plant, arm)
    inertia = np.diag(plant.CalcMassMatrix(ctx))[idx]
    rate = (np.asarray(coulomb) / smoothing + np.asarray(viscous)) / inertia * plant_step
    if np.any(rate >= 2.0):
        k = int(np.argmax(rate))
        raise ConfigError(
            f"hardware.friction_smoothing_rad_s: {smoothing!r} is too small for the plant "
            f"step {plant_step:g} s: joint {names[k]}'s friction slope over its inertia is "
            f"{rate[k] / plant_step:.3g} 1/s, above 2/step; raise it to at least "
            f"{smoothing * rate[k] / 2 * 1.05:.3g} or lower that joint's friction")


def add_friction(builder, hardware, state, plant, arm, plant_step, names, q0):
    """Joint friction as a generalized force on the plant's velocities, and the friction
    torque on the arm's joints (None, None: no friction)."""
    if not (any(hardware.coulomb) or any(hardware.viscous)):
        return None, None
    n = plant.num_velocities(arm)
    coulomb = hardware.coulomb or [0.0] * n
    viscous = hardware.viscous or [0.0] * n
    check_friction_step(coulomb, viscous, hardware.friction_smoothing_rad_s, plant, arm,
                        plant_step, names, q0)
    friction = builder.AddNamedSystem("joint_friction", JointFriction(
        coulomb, viscous, hardware.friction_smoothing_rad_s))
    builder.Connect(state, friction.state)
    force = friction.generalized_force
    if plant.num_velocities() != n:            # the arm's joints among the plant's
        place = np.zeros((plant.num_velocities(), n))
        place[_arm_velocity_indices(plant, arm), np.arange(n)] = 1.0
        scatter = builder.AddNamedSystem("friction_on_the_arm", MatrixGain(place))
        builder.Connect(force, scatter.get_input_port())
        force = scatter.get_output_port()
    return force, friction.generalized_force


def _sensed_positions(builder, hardware, state, n, q0):
    """The positions as the sensors see them, before sampling: through the backlash, plus
    noise, quantised by the encoders (so every reading is a whole tick, and the noise
    makes it jitter across ticks)."""
    split = builder.AddNamedSystem("true_state", Demultiplexer([n, n]))
    builder.Connect(state, split.get_input_port())
    q = split.get_output_port(0)
    h = hardware.sensor_period
    if any(hardware.backlash_rad):
        play = builder.AddNamedSystem("backlash", Backlash(
            0.5 * np.asarray(hardware.backlash_rad), h, q0))
        builder.Connect(q, play.position)
        q = play.sensed_position
    if hardware.position_noise_rad:
        noise = builder.AddNamedSystem("position_noise", RandomSource(
            RandomDistribution.kGaussian, n, h))
        sigma = builder.AddNamedSystem("noise_sigma", Gain(hardware.position_noise_rad, n))
        total = builder.AddNamedSystem("noisy_position", Adder(2, n))
        builder.Connect(noise.get_output_port(), sigma.get_input_port())
        builder.Connect(q, total.get_input_port(0))
        builder.Connect(sigma.get_output_port(), total.get_input_port(1))
        q = total.get_output_port()
    if hardware.encoder_ticks:
        enc = builder.AddNamedSystem("encoders", RotaryEncoders([hardware.encoder_ticks] * n))
        builder.Connect(q, enc.get_input_port())
        q = enc.get_output_port()
    return q


def on_encoder_grid(q, ticks):
    """q as encoders of `ticks` per revolution read it (RotaryEncoders floors to a whole
    tick); q itself when ticks is 0."""
    if not ticks:
        return np.asarray(q, dtype=float)
    step = 2.0 * math.pi / ticks
    return np.floor(np.asarray(q, dtype=float) / step) * step


def velocity_filter(cutoff_hz, n, period):
    """Exponential smoothing y_k = a y_(k-1) + (1 - a) d_k of the backward difference
    d_k, a = exp(-2 pi f_c h), as a discrete LinearSystem whose output reads the current
    input (so it adds no sample of delay)."""
    a = math.exp(-2.0 * math.pi * cutoff_hz * period)
    I = np.eye(n)
    return LinearSystem(a * I, (1.0 - a) * I, a * I, (1.0 - a) * I, period)


def set_sensors_at_rest(sensors, context, x0):
    """The sensors' memories as if the arm had rested at x0 before: the sample holds q0
    as the encoders read it, the derivative's history is that twice, the latency queue
    holds [it; 0] (a ZeroOrderHold's state is its held value; a DiscreteTimeDelay's its
    queue)."""
    sample, derivative, delay, ticks = sensors
    n = x0.size // 2
    q0 = on_encoder_grid(x0[:n], ticks)
    sample.SetVectorState(sample.GetMyMutableContextFromRoot(context), q0)
    ctx = derivative.GetMyMutableContextFromRoot(context)
    ctx.SetDiscreteState(0, q0)
    ctx.SetDiscreteState(1, q0)
    if delay is not None:
        ctx = delay.GetMyMutableContextFromRoot(context)
        size = ctx.get_discrete_state(0).size()
        rest = np.concatenate([q0, np.zeros(n)])
        ctx.SetDiscreteState(0, np.tile(rest, size // rest.size))


def add_sensing(builder, hardware, state, n, q0):
    """The sensors between the arm and the controller: (the measured state port, the
    sensors' memories (sample, derivative, latency) to set at rest), or (state, None)."""
    if not hardware.sensing:
        return state, None
    h = hardware.sensor_period
    q = _sensed_positions(builder, hardware, state, n, q0)
    sample = builder.AddNamedSystem("joint_state_sample", ZeroOrderHold(h, n))
    derivative = builder.AddNamedSystem("velocity_estimate", DiscreteDerivative(
        n, h, suppress_initial_transient=False))
    builder.Connect(q, sample.get_input_port())
    builder.Connect(q, derivative.get_input_port())
    v = derivative.get_output_port()
    if hardware.velocity_filter_hz:
        lowpass = builder.AddNamedSystem("velocity_filter", velocity_filter(
            hardware.velocity_filter_hz, n, h))
        builder.Connect(v, lowpass.get_input_port())
        v = lowpass.get_output_port()
    measured = builder.AddNamedSystem("measured_state", Multiplexer([n, n]))
    builder.Connect(sample.get_output_port(), measured.get_input_port(0))
    builder.Connect(v, measured.get_input_port(1))
    out = measured.get_output_port()
    delay = delay_stage(h, _steps(hardware.sensor_latency_s, h), 2 * n)
    if delay is not None:
        builder.AddNamedSystem("sensor_latency", delay)
        builder.Connect(out, delay.get_input_port())
        out = delay.get_output_port()
    return out, (sample, derivative, delay, hardware.encoder_ticks)


@dataclass
class HardwareInputs:
    """What the hardware slot needs of the loop: the arm it sits on (the world's plant and
    arm instance, the true arm's deviation), its limits and rest state, and the seed."""

    plant: typing.Any                # the world's MultibodyPlant
    arm: typing.Any                  # the arm's ModelInstanceIndex
    true_arm: ArmDeviation
    effort_limits: np.ndarray
    x0: np.ndarray                   # the arm's initial state [q0; v0]
    seed: int
    plant_step: float                # 0: a continuous plant
    joint_names: tuple
    gripper_opening: typing.Optional[float] = None
    gravity_gate: bool = False       # an input `gravity_gate` switches g(q) (the robot)
    description: typing.Any = None   # the arm's models.ArmDescription (None: Baxter)

    @property
    def state(self):
        """The arm's [q; v] output port on the world's plant."""
        return self.plant.get_state_output_port(self.arm)


class Twin(Diagram):
    """The hardware slot's effects between the controller and the arm, one Drake Diagram
    (see the module docstring for its ports). `set_rest_state(context, x0)` sets the
    sensors' memories as if the arm had rested at x0; `logged` maps the log names of the
    stages that exist to their output ports."""

    def __init__(self, hardware, inputs: HardwareInputs):
        Diagram.__init__(self)
        n = inputs.effort_limits.size
        builder = DiagramBuilder()
        command = builder.AddNamedSystem("command", PassThrough(n))
        state = builder.AddNamedSystem("arm_state", PassThrough(2 * n))
        builder.ExportInput(command.get_input_port(), "command")
        builder.ExportInput(state.get_input_port(), "arm_state")
        q = state.get_output_port()
        gate = None
        if inputs.gravity_gate:
            gate = builder.AddNamedSystem("gravity_gate", PassThrough(1))
            builder.ExportInput(gate.get_input_port(), "gravity_gate")
            gate = gate.get_output_port()
        measured, self._sensors = add_sensing(builder, hardware, q, n, inputs.x0[:n])
        path = add_command_path(builder, hardware, command.get_output_port(), q,
                                inputs.true_arm, inputs.effort_limits, inputs.seed,
                                inputs.plant_step, inputs.gripper_opening, gate,
                                inputs.description)
        force, friction = add_friction(builder, hardware, q, inputs.plant, inputs.arm,
                                       inputs.plant_step, inputs.joint_names, inputs.x0[:n])
        self.logged = _export(builder, path, command.get_output_port(), q, measured, friction)
        self.has_friction = force is not None
        if force is not None:
            builder.ExportOutput(force, "generalized_force")
        builder.BuildInto(self)
        self.set_name("twin")

    def set_rest_state(self, context, x0):
        """The sensors at rest at x0 (context: the root context holding this twin's)."""
        if self._sensors is not None:
            set_sensors_at_rest(self._sensors, context, x0)


def _export(builder, path, command, state, measured, friction):
    """Export the actuation, the measured state and each intermediate stage that exists;
    returns {log name: output port name} of the stages."""
    builder.ExportOutput(path.applied, "actuation")
    builder.ExportOutput(measured, "measured_state")
    for name, port, before in (("command_held", path.held, command),
                               ("command_demanded", path.demanded, path.held)):
        if port is not before:
            builder.ExportOutput(port, name)
    stages = (("measured_state", "measured_state", measured, state),
              ("tau_held", "command_held", path.held, command),
              ("tau_demanded", "command_demanded", path.demanded, path.held),
              ("tau_applied", "actuation", path.applied, path.demanded))
    logged = {log: name for log, name, port, before in stages if port is not before}
    if friction is not None:
        builder.ExportOutput(friction, "friction_torque")
        logged["tau_friction"] = "friction_torque"
    return logged


@dataclass
class HardwarePorts:
    """What the hardware slot hands the loop: the input the controller's command goes to
    (None: straight to the arm), the actuation for the arm (None: the command itself), the
    state the controller measures, the ports to log, and the twin (None on the ideal arm)."""

    command: typing.Optional[InputPort]
    actuation: typing.Optional[OutputPort]
    measured: OutputPort
    logs: dict
    twin: typing.Optional[Twin] = None

    @staticmethod
    def ideal(inputs):
        """The ideal arm: nothing in between."""
        return HardwarePorts(command=None, actuation=None, measured=inputs.state, logs={})

    def set_rest_state(self, context, x0):
        if self.twin is not None:
            self.twin.set_rest_state(context, x0)


def add_twin(builder, hardware, inputs: HardwareInputs):
    """The Twin of `hardware`, its arm_state fed and its friction on the plant; the loop
    connects the controller's command to HardwarePorts.command."""
    twin = builder.AddSystem(Twin(hardware, inputs))
    builder.Connect(inputs.state, twin.GetInputPort("arm_state"))
    if twin.has_friction:
        builder.Connect(twin.GetOutputPort("generalized_force"),
                        inputs.plant.get_applied_generalized_force_input_port())
    logs = {log: twin.GetOutputPort(name) for log, name in twin.logged.items()}
    return HardwarePorts(command=twin.GetInputPort("command"),
                         actuation=twin.GetOutputPort("actuation"),
                         measured=twin.GetOutputPort("measured_state"), logs=logs, twin=twin)
