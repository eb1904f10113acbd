"""The welded world: Baxter's true arm (with its model errors) and the scene, the block
welded, on a continuous plant: the rigid-body model (1), for the exact checks and Drake's
linearisation."""

import dataclasses
from dataclasses import dataclass

from pydrake.geometry import CollisionFilterDeclaration
from pydrake.multibody.plant import AddMultibodyPlant, ApplyMultibodyPlantConfig, MultibodyPlant
from pydrake.multibody.tree import BodyIndex

from baxter_nash import models
from baxter_nash.diagrams.arm import TRUE_ARM_STREAM, add_arm
from baxter_nash.diagrams.hardware import Hardware
from baxter_nash.diagrams.world.parts import WorldParts


def default_plant_config():
    """Drake's MultibodyPlantConfig of a continuous plant (the welded world's)."""
    from pydrake.multibody.plant import MultibodyPlantConfig
    return MultibodyPlantConfig(time_step=0.0, discrete_contact_approximation="lagged",
                                use_sampled_output_ports=False)


def add_welded_world(builder, scenario, geometry=False):
    """The true arm and, with its geometry, the scene (block welded) in a plant made from
    plant_config.

    The block is welded and the arm's own cylinders overlap at the joints, so every
    collision would be filtered out: the geometry is there for the pictures only. The
    simulation leaves the SceneGraph out (geometry False: the continuous loop runs about
    1.4 times faster, a discrete plant steps 40 % faster without the geometry queries),
    and with it the scene, whose bodies are welded to the world and move nothing (the
    arm's motion is the same to the bit; the ideal run 13 % faster); the replay draws a
    run afterwards on a plant with geometry and the scene (loop.replay).
    """
    if not geometry:
        plant = builder.AddNamedSystem("baxter", MultibodyPlant(scenario.plant_config.time_step))
        ApplyMultibodyPlantConfig(scenario.plant_config, plant)
        arm = add_arm(plant, scenario.plant, scenario.seed, TRUE_ARM_STREAM,
                      description=scenario.arm_description)
        plant.Finalize()
        return WorldParts(plant, None, arm, None, description=scenario.arm_description)
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("baxter")
    arm = add_arm(plant, scenario.plant, scenario.seed, TRUE_ARM_STREAM,
                  description=scenario.arm_description, pictures=True)
    scene = models.add_pick_and_place_scene(plant)
    plant.Finalize()
    everything = plant.CollectRegisteredGeometries(
        [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(everything))
    return WorldParts(plant, scene_graph, arm, scene, description=scenario.arm_description)


@dataclass
class Welded:
    """`world: !Welded {}`: the block welded, only its picture moves in the replay; the
    grasp point is the gripper frame of the bare arm."""

    gripper_opening = None        # the controller's model carries no gripper

    def validate(self, scenario):
        return self

    needs_gripper = False

    def plan_inputs(self, trajectory_duration, arm):
        """The arguments of loop.task.plan_pick_and_place for this world: the grasp point
        at the arm's tool frame, no dwells."""
        return (float(trajectory_duration), 0.0, 0.0, 0.0)

    def add_to(self, builder, scenario, geometry=False):
        return add_welded_world(builder, scenario, geometry)

    def command_with_task(self, builder, command, state, model, plan, arm):
        """The controller's command as the task adjusts it (nothing here)."""
        return command

    def add_task(self, builder, parts, plan, grasp_period):
        """The task's own systems and the ports they log (none here)."""
        return {}

    def set_initial_state(self, parts, plant_context):
        pass

    def metrics(self, result):
        """The task's own metrics (none here: the tracking metrics say it all)."""
        return {}

    def task_status(self, metrics, result):
        """The task cannot fail but by the tracking: None."""
        return None

    def rigid_counterpart(self, scenario):
        """The scenario itself: no free body."""
        return scenario

    def welded_counterpart(self, scenario):
        """The scenario on a continuous plant, without hardware: linearisable."""
        return dataclasses.replace(scenario, hardware=Hardware(),
                                   plant_config=default_plant_config())

    def ideal_plant_config(self, scenario):
        """The plant of this world's ideal run (the paper's "simulated"): continuous."""
        return default_plant_config()

    def description(self):
        return ("The world is the rigid-body model (1) without contact: the block is "
                "welded and only its picture moves in the replay.")
