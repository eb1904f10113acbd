"""A torque plus g(q): Drake's InverseDynamics in gravity-compensation mode and an Adder,
as Drake's simulated iiwa driver adds it (the robot's own compensation, a controller's
gravity term, or a controller's estimate of what the joints will be asked for)."""

from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.primitives import Adder


def add_plus_gravity(builder, plant, state, torque, gravity_name, total_name):
    """Output port of torque + g(q), g from `plant` at the `state` port's [q; v]."""
    gravity = builder.AddNamedSystem(gravity_name, InverseDynamics(
        plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    builder.Connect(state, gravity.get_input_port_estimated_state())
    total = builder.AddNamedSystem(total_name, Adder(2, plant.num_velocities()))
    builder.Connect(torque, total.get_input_port(0))
    builder.Connect(gravity.get_output_port_generalized_force(), total.get_input_port(1))
    return total.get_output_port()
