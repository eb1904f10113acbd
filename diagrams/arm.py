"""The arm: the scenario's `arm:` slot (which arm), and the arm as simulated or modelled
(its description with an ArmDeviation: mass scale, payload, perturbed links, damping), as
a standalone plant or added to a world's plant.

    arm: !Baxter {}                       the project's Baxter left arm (the default)
    arm: !Description {robot: panda}      a robot of example-robot-data ([arms] extra)
    arm: !Urdf {file: ..., joints: [...], tool_frame: ..., home: [...]}   any URDF
"""

import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from baxter_nash import models
from baxter_nash.models import generate
from baxter_nash.diagrams.config.validators import check_bool, check_number, fail
from baxter_nash.diagrams.config.yaml_schema import ConfigError


@dataclass
class Baxter:
    """`arm: !Baxter {}`: Baxter's left arm, from the manufacturer's figures
    (models/baxter_left_arm.toml), with the contact world's parallel gripper."""

    def validate(self, prefix="arm"):
        return self

    def describe(self, gripper=False):
        return models.BAXTER


@dataclass
class Description:
    """`arm: !Description {robot: panda}`: a robot description of example-robot-data
    (`pip install '.[arms]'`), as models/arms/ROBOT.toml places and weights it."""

    robot: str = "panda"

    def validate(self, prefix="arm"):
        from baxter_nash.models import arms
        if self.robot not in arms.described_robots():
            fail(f"{prefix}.robot", self.robot,
                 f"choose one of {', '.join(arms.described_robots())}")
        self.describe()
        return self

    def describe(self, gripper=False):
        """The arm; with gripper, the arm the contact world carries its gripper on."""
        from baxter_nash.models import arms
        try:
            return arms.described_arm(self.robot, gripper)
        except models.ModelFileError as exc:
            raise ConfigError(str(exc)) from None


@dataclass
class Urdf:
    """`arm: !Urdf {...}`: any URDF. joints: the actuated joints, in order (every other
    movable joint is fixed); tool_frame: the task's grasp frame, its z the approach;
    home: a posture; mount_xyz/mount_rpy: where its root link is welded in the world
    (the table is at x 0.40-1.10 m, y -0.25-0.85 m, its top at z -0.20 m); short_names:
    for tables and figures; q11, l11, q3: the default game's per-joint weights, and
    integral_levels NashIntegral's default design levels (absent: Baxter's medians 7, 25,
    20 and 10); packages: {name: directory} for package:// URLs."""

    file: str = ""
    joints: list[str] = field(default_factory=list)
    tool_frame: str = ""
    home: list[float] = field(default_factory=list)
    mount_xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    mount_rpy: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    short_names: typing.Optional[list[str]] = None
    q11: typing.Optional[list[float]] = None
    l11: typing.Optional[list[float]] = None
    q3: typing.Optional[list[float]] = None
    integral_levels: typing.Optional[list[int]] = None
    packages: dict[str, str] = field(default_factory=dict)

    def validate(self, prefix="arm"):
        if not self.file or not Path(self.file).is_file():
            fail(f"{prefix}.file", self.file, "give the path of an existing URDF file")
        if not self.joints:
            fail(f"{prefix}.joints", self.joints, "name the actuated joints, in order")
        n = len(self.joints)
        for name in ("home", "short_names", "q11", "l11", "q3", "integral_levels"):
            value = getattr(self, name)
            if value is not None and len(value) != n:
                fail(f"{prefix}.{name}", value, f"give {n} values, one per joint")
        for name in ("home", "q11", "l11", "q3", "mount_xyz", "mount_rpy"):
            for x in getattr(self, name) or []:
                if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                    fail(f"{prefix}.{name}", getattr(self, name), "give finite numbers")
        for k in self.integral_levels or []:
            if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= 24:
                fail(f"{prefix}.integral_levels", self.integral_levels,
                     "give whole stiffness levels from 0 to 24")
        if len(self.mount_xyz) != 3 or len(self.mount_rpy) != 3:
            fail(f"{prefix}.mount_xyz/mount_rpy", [self.mount_xyz, self.mount_rpy],
                 "give three numbers each")
        if not self.tool_frame:
            fail(f"{prefix}.tool_frame", self.tool_frame, "name the grasp frame's link")
        self.describe()
        return self

    def describe(self, gripper=False):
        from baxter_nash.models import arms
        try:
            return arms.urdf_arm(
                Path(self.file).resolve(), tuple(self.joints), self.tool_frame,
                tuple(self.home), name=f"urdf-{Path(self.file).stem}",
                short_names=_tuple(self.short_names), q11=_tuple(self.q11),
                l11=_tuple(self.l11), q3=_tuple(self.q3),
                integral_levels=_tuple(self.integral_levels), mount_xyz=tuple(self.mount_xyz),
                mount_rpy=tuple(self.mount_rpy), packages=tuple(sorted(self.packages.items())))
        except (ValueError, OSError, models.ModelFileError) as exc:
            raise ConfigError(f"arm: {self.file}: {exc}") from None


def _tuple(values):
    return None if values is None else tuple(values)


ARMS = (Baxter, Description, Urdf)
Arm = typing.Union[ARMS]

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

    def link_changes(self, seed, stream, arm=models.BAXTER):
        """{link: models.LinkChange} drawn at this level from (seed, stream): mass and
        inertia factors 1 + level N(0, 1) (at least 0.5), and the centre of mass moved
        by level |com| N(0, I/3) in the link frame. Empty at level 0."""
        if not self.link_perturbation:
            return {}
        rng = np.random.default_rng([seed, stream])
        level = self.link_perturbation
        changes = {}
        for name, com in zip(arm.link_names, arm.link_coms):
            m, i = np.maximum(0.5, 1.0 + level * rng.standard_normal(2))
            offset = level * np.linalg.norm(com) * rng.standard_normal(3) / np.sqrt(3.0)
            changes[name] = models.LinkChange(float(m), float(i), tuple(offset.tolist()))
        return changes


# Random streams of the scenario's seed (the initial error draws from the seed alone).
TRUE_ARM_STREAM, MODEL_STREAM = 1, 2


def add_arm(plant, model, seed, stream, lumped_gripper=None, description=models.BAXTER,
            pictures=False):
    """The arm of `description` with an ArmDeviation's errors, its link perturbation drawn
    from (seed, stream); with_gripper (or lumped_gripper, a finger half-opening) adds the
    gripper as one body; pictures: drawn with the manufacturer's meshes where available."""
    arm = models.add_arm_model(plant, description, mass_scale=model.mass_scale,
                               payload_kg=model.payload_kg,
                               link_changes=model.link_changes(seed, stream, description),
                               damping_scale=model.damping_scale,
                               payload_offset=model.payload_offset_m, pictures=pictures)
    if lumped_gripper is None and model.with_gripper:
        lumped_gripper = generate.BLOCK_SIZE / 2
    if lumped_gripper is not None:
        models.add_gripper_mass(plant, arm, lumped_gripper, description)
    return arm


def arm_plant(model, seed=0, stream=MODEL_STREAM, gravity=True, gripper_opening=None,
              description=models.BAXTER):
    """A standalone, finalised arm plant with an ArmDeviation's errors (a controller's model,
    or the robot's own model of itself); gravity False switches its gravity off;
    gripper_opening: the gripper's mass as one rigid body, fingers at this half-opening
    (the contact world's arm carries its gripper)."""
    plant = MultibodyPlant(0.0)
    arm = add_arm(plant, model, seed, stream, gripper_opening, description)
    if not gravity:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    return plant, arm


