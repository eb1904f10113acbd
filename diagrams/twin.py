"""The hardware slot's systems: Drake primitives between the controller and the arm.

    command ──► [+ g(q) of the robot's model] ──► [Saturation] ──► plant actuation
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import OutputPort
from pydrake.systems.primitives import Adder, Saturation

from .world import arm_plant


@dataclass
class CommandPath:
    """demanded: what the arm is asked for (command plus the robot's compensation);
    applied: what reaches the plant's actuation input."""

    demanded: OutputPort
    applied: OutputPort


def add_robot_gravity_compensation(builder, command, state, robot_model):
    """command + g(q), g from the robot's own model (Drake's InverseDynamics in
    gravity-compensation mode and an Adder, as Drake's simulated iiwa driver does)."""
    plant, _ = arm_plant(robot_model)
    gravity = builder.AddNamedSystem("robot_gravity_compensation", InverseDynamics(
        plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    gravity.plant_model = plant     # InverseDynamics does not keep its plant alive
    builder.Connect(state, gravity.get_input_port_estimated_state())
    n = plant.num_velocities()
    total = builder.AddNamedSystem("robot_command_adder", Adder(2, n))
    builder.Connect(command, total.get_input_port(0))
    builder.Connect(gravity.get_output_port_generalized_force(), total.get_input_port(1))
    return total.get_output_port()


def add_command_path(builder, hardware, command, state, robot_model, effort_limits):
    """The hardware's way from the controller's command to the arm's actuation."""
    demanded = command
    if hardware is not None and hardware.gravity_by_robot:
        demanded = add_robot_gravity_compensation(builder, command, state, robot_model)
    applied = demanded
    if hardware is not None and hardware.saturation:
        clip = builder.AddNamedSystem("effort_limits", Saturation(-effort_limits, effort_limits))
        builder.Connect(demanded, clip.get_input_port())
        applied = clip.get_output_port()
    return CommandPath(demanded=demanded, applied=applied)
