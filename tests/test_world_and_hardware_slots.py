"""The world and hardware slots are open, as the controller slot is: a world and a hardware
effect defined here run through the package's builder, each checked against an
independent reference."""

import dataclasses

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.primitives import Gain

from baxter_nash import diagrams
from baxter_nash.diagrams import Hardware, Nash, Scenario
from baxter_nash.diagrams.arm import TRUE_ARM_STREAM, add_arm
from baxter_nash.diagrams.hardware.twin import HardwarePorts
from baxter_nash.diagrams.world import Welded, WorldParts


@dataclasses.dataclass
class BareArm(Welded):
    """A world of its own: the true arm alone, no table, block or obstacle (they are
    welded and take part in no contact in the welded world, so the arm's run is the same)."""

    def add_to(self, builder, scenario):
        plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
        arm = add_arm(plant, scenario.plant, scenario.seed, TRUE_ARM_STREAM)
        plant.Finalize()
        bodies = [plant.get_body(b) for b in plant.GetBodyIndices(arm)]
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeWithin(plant.CollectRegisteredGeometries(bodies)))
        return WorldParts(plant, scene_graph, arm, scene=arm)

    def metrics(self, result):
        return {"bare_arm": {"bodies": result.loop.plant.num_bodies()}}

    def task_status(self, metrics, result):
        return None


@dataclasses.dataclass
class ActuatorGain(Hardware):
    """A hardware effect of its own: a torque-constant error, every joint delivers `gain`
    times its command."""

    gain: float = 1.1

    @property
    def is_ideal(self):
        return False

    def add_to(self, builder, inputs):
        n = inputs.effort_limits.size
        gained = builder.AddNamedSystem("actuator_gain", Gain(self.gain, n))
        return HardwarePorts(command=gained.get_input_port(), actuation=gained.get_output_port(),
                             measured=inputs.state, logs={"tau_applied": gained.get_output_port()})


def test_a_world_from_outside_the_package_runs_through_the_builder(measured):
    base = Scenario(controller=Nash(preset="paper"), duration=6.0)
    welded = diagrams.simulate(base)
    bare = diagrams.simulate(dataclasses.replace(base, world=BareArm()))
    assert bare.status.ok
    # its own plant: with the geometry that the simulated welded world leaves out
    assert bare.loop.plant.geometry_source_is_registered()
    assert not welded.loop.plant.geometry_source_is_registered()
    assert bare.metrics["bare_arm"]["bodies"] == bare.loop.plant.num_bodies()
    assert bare.metrics["config"]["world"]["_tag"] == "!BareArm"
    np.testing.assert_array_equal(bare.t, welded.t)
    measured("bare arm against the welded world: max |q - q_welded| (rad)",
             np.max(np.abs(bare.q - welded.q)))
    assert np.max(np.abs(bare.q - welded.q)) <= 1e-9


def test_a_hardware_effect_from_outside_the_package_runs_through_the_builder(measured):
    """On an undamped arm: with the joints' damping a law that cancels it (eq. (8)) turns
    W2 (M/d = 0.86 ms) unstable once its torque is scaled up."""
    undamped = diagrams.ArmDeviation(damping_scale=0.0)
    base = Scenario(controller=Nash(preset="paper"), duration=6.0, plant=undamped,
                    controller_model=undamped)
    gained = diagrams.simulate(dataclasses.replace(base, hardware=ActuatorGain(gain=1.1)))
    assert gained.status.ok
    tau, applied = gained.series["tau"], gained.series["tau_applied"]
    np.testing.assert_allclose(applied, 1.1 * tau, rtol=1e-12, atol=1e-12)
    ideal = diagrams.simulate(base)
    measured("actuators at 1.1: final error, ideal (rad)",
             [gained.metrics["final_error_max_rad"], ideal.metrics["final_error_max_rad"]])
    assert gained.metrics["final_error_max_rad"] > 100 * ideal.metrics["final_error_max_rad"]
    # The arm moved as its dynamics say it does under 1.1 tau (not tau): the logged
    # velocities' central differences against M^-1 (u + tau_g - C v), from Drake's terms
    # of the (undamped) true arm.
    plant = gained.loop.plant
    ctx = plant.CreateDefaultContext()
    h = gained.t[1] - gained.t[0]

    def acceleration(k, torque):
        plant.SetPositionsAndVelocities(ctx, np.concatenate([gained.q[k], gained.v[k]]))
        rhs = torque + plant.CalcGravityGeneralizedForces(ctx) - plant.CalcBiasTerm(ctx)
        return np.linalg.solve(plant.CalcMassMatrix(ctx), rhs)
    worst = []
    for k in (50, 150, 250, 350, 450):
        seen = (gained.v[k + 1] - gained.v[k - 1]) / (2 * h)
        got, full = acceleration(k, applied[k]), acceleration(k, tau[k])
        worst.append(np.linalg.norm(seen - got) / np.linalg.norm(full - got))
    measured("|vdot_logged - vdot(1.1 tau)| / |vdot(tau) - vdot(1.1 tau)|, worst sample",
             max(worst))
    assert max(worst) < 0.05


def test_the_twin_is_one_diagram_with_named_ports_and_the_ideal_arm_builds_nothing():
    from baxter_nash.diagrams.hardware.twin import Twin
    twin = diagrams.build_closed_loop(diagrams.load_scenario("scenarios/baxter_twin.yaml"),
                                      log=False)
    (system,) = [s for s in twin.diagram.GetSystems() if isinstance(s, Twin)]
    inputs = {system.get_input_port(k).get_name() for k in range(system.num_input_ports())}
    outputs = {system.get_output_port(k).get_name() for k in range(system.num_output_ports())}
    assert inputs == {"command", "arm_state"}
    assert {"actuation", "measured_state", "generalized_force"} <= outputs
    ideal = diagrams.build_closed_loop(Scenario(hardware=Hardware()), log=False)
    assert Hardware().is_ideal and ideal.hardware.twin is None
    assert not any(isinstance(s, Twin) for s in ideal.diagram.GetSystems())
    assert not Hardware(gravity_compensation="robot").is_ideal
