"""Baxter's left arm and the pick-and-place scene as Drake models, and their loader.

`ARM` describes the arm once (model URL, joint names, the paper's short names, home
posture, frames); everything else reads the number of joints and the limits from the
plant. The model files are generated from `baxter_left_arm.toml` by `models.generate`.
"""

from __future__ import annotations

import tomllib
import typing
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MODELS_DIR = Path(__file__).resolve().parent
PACKAGE_NAME = "baxter_nash_models"
PACKAGE_XML = MODELS_DIR / "package.xml"
SCENE_URL = f"package://{PACKAGE_NAME}/pick_and_place_scene.urdf"


class ModelFileError(RuntimeError):
    """A model file is missing or cannot be parsed; the message names the file."""


@dataclass(frozen=True)
class ArmDescription:
    """What the rest of the project needs to know about an arm model, in one place: the
    only holder of joint counts, joint names and per-joint choices."""

    name: str                # "baxter", "panda", ... (what the scenario's arm slot names)
    url: str                 # package:// or file:// URL of the URDF
    joint_names: tuple       # the model's joint names, in order
    short_names: tuple       # short names of the same joints (the paper's for Baxter)
    home_q: tuple            # a relaxed posture, rad
    gripper_frame: str       # tool centre point, the task's targets (its z the approach)
    instance_name: str       # the model instance the URDF adds
    link_names: tuple        # the links that carry mass
    link_coms: tuple         # their centres of mass in the link frames, m
    q11: tuple               # the default game's per-joint weights (games.arm_game)
    l11: tuple
    q3: tuple                # the third player's per-joint weights
    integral_levels: tuple   # NashIntegral's default design: stiffness levels per joint
    spring_stiffness: tuple = ()   # the maker's stock joint springs, N m / rad (Baxter's)
    spring_damping: tuple = ()     # and their damping, N m s / rad
    root_link: str = ""      # welded to the world at `mount` ("": the URDF welds itself)
    mount: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))    # xyz (m), rpy (rad)
    contact_gripper: bool = False   # the contact world's gripper fits its flange
    gripper: typing.Any = None      # that gripper's GripperDescription (None: Baxter's)
    packages: tuple = ()     # (name, directory) pairs the URDF's package:// URLs need

    @property
    def n_joints(self):
        return len(self.joint_names)

    @property
    def home(self):
        return np.array(self.home_q)

    @property
    def is_baxter(self):
        return self.name == "baxter"


def _joint_column(table, key):
    return tuple(float(j[key]) for j in table["joint"])


def _baxter_left_arm():
    with open(MODELS_DIR / "baxter_left_arm.toml", "rb") as f:
        table = tomllib.load(f)
    return ArmDescription(
        name="baxter", url=f"package://{PACKAGE_NAME}/baxter_left_arm.urdf",
        joint_names=tuple(j["urdf_name"] for j in table["joint"]),
        short_names=tuple(j["name"] for j in table["joint"]),
        home_q=_joint_column(table, "home"),
        gripper_frame="left_gripper", instance_name="baxter_left_arm",
        link_names=tuple(link["name"] for link in table["link"]),
        link_coms=tuple(tuple(link["com"]) for link in table["link"]),
        q11=_joint_column(table, "q11"), l11=_joint_column(table, "l11"),
        q3=_joint_column(table, "q3"),
        integral_levels=tuple(int(j["integral_level"]) for j in table["joint"]),
        spring_stiffness=_joint_column(table, "spring_stiffness"),
        spring_damping=_joint_column(table, "spring_damping"), contact_gripper=True)


ARM = _baxter_left_arm()
BAXTER = ARM


@dataclass(frozen=True)
class LinkChange:
    """How one link of the true arm departs from the model: mass and rotational inertia
    scaled, centre of mass moved (m, in the link frame)."""

    mass_factor: float = 1.0
    inertia_factor: float = 1.0
    com_offset: tuple = (0.0, 0.0, 0.0)


def model_file(url):
    """The file behind a package://baxter_nash_models/... or file:// URL."""
    if url.startswith("file://"):
        return Path(url[len("file://"):])
    return MODELS_DIR / url.split("/", 3)[3]


def _checked(path, what):
    if not path.is_file():
        raise ModelFileError(f"{what} model file not found: {path} (regenerate it with "
                             "`python scripts/generate_models.py`, or pass an existing file)")
    try:
        return ET.parse(path)
    except ET.ParseError as exc:
        raise ModelFileError(f"{what} model file {path} is corrupt: {exc}") from None


def changed_inertia_urdf(tree, mass_scale=1.0, link_changes=None, damping_scale=1.0):
    """The URDF text with every link's mass and inertia times mass_scale, each link in
    `link_changes` ({name: LinkChange}) changed as well, and every joint's damping times
    damping_scale."""
    link_changes = link_changes or {}
    for dynamics in tree.getroot().iter("dynamics"):
        dynamics.set("damping", repr(float(dynamics.get("damping")) * damping_scale))
    for link in tree.getroot().iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        change = link_changes.get(link.get("name"), LinkChange())
        m = inertial.find("mass")
        m.set("value", repr(float(m.get("value")) * mass_scale * change.mass_factor))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key)) * mass_scale * change.inertia_factor))
        origin = inertial.find("origin")
        xyz = np.array([float(x) for x in origin.get("xyz").split()]) + change.com_offset
        origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
    return ET.tostring(tree.getroot(), encoding="unicode")


def _parser(plant):
    from pydrake.multibody.parsing import Parser

    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    return parser


def add_arm_model(plant, arm=ARM, mass_scale=1.0, payload_kg=0.0, link_changes=None,
                  damping_scale=1.0, payload_offset=0.0, pictures=False):
    """Add `arm` (welded to the world at its mount) to `plant`; its model instance.

    mass_scale multiplies every link's mass and inertia (a deliberately wrong model);
    link_changes ({link name: LinkChange}) perturbs single links; payload_kg welds a
    solid sphere of that mass (radius 3 cm) at the gripper point, or payload_offset
    beyond it along the gripper frame's z; damping_scale multiplies the joints' damping
    (Baxter's URDF's 0.7 N m s/rad, "toy numbers"). pictures: Baxter drawn with Rethink's
    meshes where the [arms] extra has them (models.baxter_meshes; the same model otherwise).
    """
    if not (np.isfinite(mass_scale) and mass_scale > 0):
        raise ValueError(f"mass_scale: must be a positive number, got {mass_scale}")
    if not (np.isfinite(damping_scale) and damping_scale >= 0):
        raise ValueError(f"damping_scale: must be a number >= 0, got {damping_scale}")
    unknown = set(link_changes or {}) - set(arm.link_names)
    if unknown:
        raise ValueError(f"link_changes: unknown links {sorted(unknown)}; the arm's links are "
                         f"{', '.join(arm.link_names)}")
    path = model_file(arm.url)
    if pictures and arm.is_baxter:
        from baxter_nash.models import baxter_meshes
        path = baxter_meshes.picture_urdf() or path
    tree = _checked(path, "arm")
    parser = _parser(plant)
    try:
        if mass_scale != 1.0 or link_changes or damping_scale != 1.0:
            text = changed_inertia_urdf(tree, mass_scale, link_changes, damping_scale)
            instances = parser.AddModelsFromString(text, "urdf")
        else:
            instances = parser.AddModels(str(path))
    except RuntimeError as exc:
        raise ModelFileError(f"arm model file {path} could not be loaded: "
                             f"{str(exc).splitlines()[0]}") from None
    instance = instances[0]
    weld_at_mount(plant, instance, arm)
    if payload_kg:
        add_payload(plant, instance, payload_kg, arm.gripper_frame, offset=payload_offset)
    return instance


def weld_at_mount(plant, instance, arm):
    """Weld the arm's root link to the world at its mount (when its URDF does not)."""
    if not arm.root_link:
        return
    from pydrake.math import RigidTransform, RollPitchYaw
    xyz, rpy = arm.mount
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(arm.root_link, instance),
                     RigidTransform(RollPitchYaw(rpy), xyz))


def add_payload(plant, instance, mass, frame_name=ARM.gripper_frame, radius=0.03, offset=0.0):
    """Weld a solid sphere of `mass` kg, centred at the gripper point (or `offset`
    beyond it along the frame's z), to the hand."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import SpatialInertia

    if not (np.isfinite(mass) and mass > 0):
        raise ValueError(f"payload_kg: must be a positive mass in kg, got {mass}")
    body = plant.AddRigidBody("payload", instance,
                              SpatialInertia.SolidSphereWithMass(mass, radius))
    plant.WeldFrames(plant.GetFrameByName(frame_name, instance), body.body_frame(),
                     RigidTransform([0.0, 0.0, offset]))
    return body


def add_pick_and_place_scene(plant, url=SCENE_URL):
    """Add the table, block, place marker and obstacle (all welded) to `plant`."""
    path = model_file(url)
    _checked(path, "scene")
    try:
        return _parser(plant).AddModels(url=url)[0]
    except RuntimeError as exc:
        raise ModelFileError(f"scene model file {path} could not be loaded: "
                             f"{str(exc).splitlines()[0]}") from None


def add_arm_and_scene(builder, mass_scale=1.0, payload_kg=0.0, time_step=0.0, arm=ARM):
    """A finalised MultibodyPlant (with its SceneGraph) of the arm and the scene in `builder`.

    Returns (plant, scene_graph, arm_instance, scene_instance).
    """
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph

    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    arm = add_arm_model(plant, arm, mass_scale=mass_scale, payload_kg=payload_kg)
    scene = add_pick_and_place_scene(plant)
    plant.Finalize()
    return plant, scene_graph, arm, scene


def arm_joints(plant, instance, arm=ARM):
    """The arm's joints, in the description's order."""
    return [plant.GetJointByName(n, instance) for n in arm.joint_names]


def arm_limits(plant, instance, arm=ARM):
    """Dict of position, velocity and effort limits and damping, in joint order."""
    joints = arm_joints(plant, instance, arm)
    actuators = {plant.get_joint_actuator(i).joint().name(): plant.get_joint_actuator(i)
                 for i in plant.GetJointActuatorIndices(instance)}
    return dict(
        lower=np.array([j.position_lower_limits()[0] for j in joints]),
        upper=np.array([j.position_upper_limits()[0] for j in joints]),
        velocity=np.array([j.velocity_upper_limits()[0] for j in joints]),
        effort=np.array([actuators[j.name()].effort_limit() for j in joints]),
        damping=np.array([j.default_damping() for j in joints]),
    )


GRIPPER_URL = f"package://{PACKAGE_NAME}/baxter_electric_gripper.urdf"
CONTACT_SCENE_URL = f"package://{PACKAGE_NAME}/pick_and_place_contact.urdf"


@dataclass(frozen=True)
class GripperDescription:
    """The parallel-jaw gripper of the contact world (models.generate's figures)."""

    url: str
    finger_joints: tuple      # both prismatic, each the half-opening of its pad's face
    tcp_offset: float         # m along the gripper frame's z: the grasp point
    stroke: tuple             # m, each finger's half-opening range
    force_limit: float        # N per finger


def _gripper():
    from baxter_nash.models import generate as g
    return GripperDescription(url=GRIPPER_URL, finger_joints=("left_finger_joint",
                                                              "right_finger_joint"),
                              tcp_offset=g.TCP_Z, stroke=g.FINGER_STROKE,
                              force_limit=g.FINGER_FORCE_LIMIT)


GRIPPER = _gripper()


def gripper_of(arm):
    """The contact world's gripper on `arm`: its own, else Baxter's on Baxter, else None."""
    if arm.gripper is not None:
        return arm.gripper
    return GRIPPER if arm.contact_gripper else None


def add_gripper(plant, arm_instance, arm=ARM, gripper=None):
    """The gripper (its own model instance; default the arm's) welded to the arm's gripper
    frame, its fingers coupled to move symmetrically (as a parallel gripper's rack does;
    a coupler constraint, which needs a discrete SAP plant)."""
    gripper = gripper or gripper_of(arm)
    path = model_file(gripper.url)
    _checked(path, "gripper")
    instance = _parser(plant).AddModels(str(path))[0]
    plant.WeldFrames(plant.GetFrameByName(arm.gripper_frame, arm_instance),
                     plant.GetFrameByName("gripper_base", instance))
    left, right = (plant.GetJointByName(j, instance) for j in gripper.finger_joints)
    plant.AddCouplerConstraint(left, right, 1.0, 0.0)
    return instance


def gripper_spatial_inertia(half_opening, gripper=GRIPPER):
    """The whole gripper's spatial inertia about the gripper frame, fingers at a
    half-opening (the controller's model carries it as one rigid body)."""
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    instance = _parser(plant).AddModels(str(model_file(gripper.url)))[0]
    base = plant.GetFrameByName("gripper_base", instance)
    plant.WeldFrames(plant.world_frame(), base)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    for name in gripper.finger_joints:
        plant.GetJointByName(name, instance).set_translation(ctx, half_opening)
    return plant.CalcSpatialInertia(ctx, base, plant.GetBodyIndices(instance))


def add_gripper_mass(plant, arm_instance, half_opening, arm=ARM):
    """The gripper as one rigid body welded at the gripper frame (fingers fixed)."""
    from pydrake.math import RigidTransform

    body = plant.AddRigidBody("gripper_lumped", arm_instance,
                              gripper_spatial_inertia(half_opening, gripper_of(arm)))
    plant.WeldFrames(plant.GetFrameByName(arm.gripper_frame, arm_instance), body.body_frame(),
                     RigidTransform())
    return body


def add_contact_scene(plant, url=CONTACT_SCENE_URL):
    """Add the contact world's table, marker and obstacle (welded) and the free block,
    resting at its pick pose by default."""
    from pydrake.math import RigidTransform
    from baxter_nash.models import generate
    instance = add_pick_and_place_scene(plant, url)
    plant.SetDefaultFloatingBaseBodyPose(plant.GetBodyByName("block", instance),
                                         RigidTransform(generate.block_pick_pose()))
    return instance
