"""The simulated world: Baxter's arm (the true one, with its model errors) and the scene."""

from __future__ import annotations

import typing
from dataclasses import dataclass

from pydrake.geometry import CollisionFilterDeclaration, SceneGraph
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, ModelInstanceIndex

from baxter_nash import models
import baxter_nash.models.generate  # noqa: F401
from baxter_nash import models


@dataclass
class World:
    plant: MultibodyPlant
    scene_graph: SceneGraph
    arm: ModelInstanceIndex
    scene: ModelInstanceIndex
    gripper: typing.Optional[ModelInstanceIndex] = None   # the contact world's


# Random streams of the scenario's seed (the initial error draws from the seed alone).
TRUE_ARM_STREAM, MODEL_STREAM = 1, 2


def add_arm(plant, model, seed, stream, lumped_gripper=None):
    """The arm with an ArmModel's errors, its link perturbation drawn from (seed, stream);
    with_gripper (or lumped_gripper, a finger half-opening) adds the gripper as one body."""
    arm = models.add_baxter_arm(plant, mass_scale=model.mass_scale, payload_kg=model.payload_kg,
                                link_changes=model.link_changes(seed, stream),
                                damping_scale=model.damping_scale,
                                payload_offset=model.payload_offset_m)
    if lumped_gripper is None and model.with_gripper:
        lumped_gripper = models.generate.BLOCK_SIZE / 2
    if lumped_gripper is not None:
        models.add_gripper_mass(plant, arm, lumped_gripper)
    return arm


def arm_plant(model, seed=0, stream=MODEL_STREAM, gravity=True, gripper_opening=None):
    """A standalone, finalised arm plant with an ArmModel's errors (a controller's model,
    or the robot's own model of itself); gravity False switches its gravity off;
    gripper_opening: the gripper's mass as one rigid body, fingers at this half-opening
    (the contact world's arm carries its gripper)."""
    plant = MultibodyPlant(0.0)
    arm = add_arm(plant, model, seed, stream, gripper_opening)
    if not gravity:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    return plant, arm


def add_welded_world(builder, scenario):
    """The true arm and the scene (block welded) in a plant made from plant_config.

    This is the rigid-body model (1) with no contact: the block is welded and the arm's
    own cylinders overlap at the joints, so every collision is filtered out.
    """
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("baxter")
    arm = add_arm(plant, scenario.plant, scenario.seed, TRUE_ARM_STREAM)
    scene = models.add_pick_and_place_scene(plant)
    plant.Finalize()
    everything = plant.CollectRegisteredGeometries(
        [plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies())])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(everything))
    return World(plant, scene_graph, arm, scene)
