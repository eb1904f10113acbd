"""The arm as simulated or modelled: Baxter's description with an ArmDeviation (mass scale,
payload, perturbed links, damping), as a standalone plant or added to a world's plant."""

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from baxter_nash import models
from baxter_nash.models import generate
from baxter_nash.diagrams.config.validators import check_bool, check_number

MASS_SCALE_RANGE = (0.01, 100.0)
PAYLOAD_MAX_KG = 200.0


@dataclass
class ArmDeviation:
    """How an arm (the simulated one, or a controller's model of it) departs from the
    manufacturer's figures: a model error, every field off by default.

    mass_scale: every link's mass and inertia times this. payload_kg: a solid sphere
    of this mass welded at the gripper point. link_perturbation: a relative level by
    which each link's mass, rotational inertia and centre of mass are perturbed at
    random (drawn from the scenario's seed; see `link_changes`). damping_scale: the
    joints' damping (the URDF's 0.7 N m s/rad) times this. with_gripper: the contact
    world's gripper carried as one rigid body (its articulated fingers only in the
    contact world itself); payload_offset_m: the payload's centre this far beyond the
    gripper frame along its z (the gripper's grasp point is models.GRIPPER.tcp_offset).
    """

    mass_scale: float = 1.0
    payload_kg: float = 0.0
    link_perturbation: float = 0.0
    damping_scale: float = 1.0
    with_gripper: bool = False
    payload_offset_m: float = 0.0

    def validate(self, prefix):
        check_number(f"{prefix}.mass_scale", self.mass_scale, *MASS_SCALE_RANGE)
        check_number(f"{prefix}.payload_kg", self.payload_kg, 0.0, PAYLOAD_MAX_KG,
                     low_open=False)
        check_number(f"{prefix}.link_perturbation", self.link_perturbation, 0.0, 0.5,
                     low_open=False)
        check_number(f"{prefix}.damping_scale", self.damping_scale, 0.0, 100.0, low_open=False)
        check_number(f"{prefix}.payload_offset_m", self.payload_offset_m, -1.0, 1.0,
                     low_open=False)
        check_bool(f"{prefix}.with_gripper", self.with_gripper)

    def link_changes(self, seed, stream):
        """{link: models.LinkChange} drawn at this level from (seed, stream): mass and
        inertia factors 1 + level N(0, 1) (at least 0.5), and the centre of mass moved
        by level |com| N(0, I/3) in the link frame. Empty at level 0."""
        if not self.link_perturbation:
            return {}
        rng = np.random.default_rng([seed, stream])
        level = self.link_perturbation
        changes = {}
        for name, com in zip(models.ARM.link_names, models.ARM.link_coms):
            m, i = np.maximum(0.5, 1.0 + level * rng.standard_normal(2))
            offset = level * np.linalg.norm(com) * rng.standard_normal(3) / np.sqrt(3.0)
            changes[name] = models.LinkChange(float(m), float(i), tuple(offset.tolist()))
        return changes


# Random streams of the scenario's seed (the initial error draws from the seed alone).
TRUE_ARM_STREAM, MODEL_STREAM = 1, 2


def add_arm(plant, model, seed, stream, lumped_gripper=None):
    """The arm with an ArmDeviation's errors, its link perturbation drawn from (seed, stream);
    with_gripper (or lumped_gripper, a finger half-opening) adds the gripper as one body."""
    arm = models.add_baxter_arm(plant, mass_scale=model.mass_scale, payload_kg=model.payload_kg,
                                link_changes=model.link_changes(seed, stream),
                                damping_scale=model.damping_scale,
                                payload_offset=model.payload_offset_m)
    if lumped_gripper is None and model.with_gripper:
        lumped_gripper = generate.BLOCK_SIZE / 2
    if lumped_gripper is not None:
        models.add_gripper_mass(plant, arm, lumped_gripper)
    return arm


def arm_plant(model, seed=0, stream=MODEL_STREAM, gravity=True, gripper_opening=None):
    """A standalone, finalised arm plant with an ArmDeviation's errors (a controller's model,
    or the robot's own model of itself); gravity False switches its gravity off;
    gripper_opening: the gripper's mass as one rigid body, fingers at this half-opening
    (the contact world's arm carries its gripper)."""
    plant = MultibodyPlant(0.0)
    arm = add_arm(plant, model, seed, stream, gripper_opening)
    if not gravity:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    return plant, arm


