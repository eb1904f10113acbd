"""Baxter's left arm and the pick-and-place scene as Drake models, and their loader."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

MODELS_DIR = Path(__file__).resolve().parent
PACKAGE_NAME = "baxter_nash_models"
ARM_URL = f"package://{PACKAGE_NAME}/baxter_left_arm.urdf"
SCENE_URL = f"package://{PACKAGE_NAME}/pick_and_place_scene.sdf"

JOINT_NAMES = ("left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2")
SHORT_NAMES = ("S0", "S1", "E0", "E1", "W0", "W1", "W2")
GRIPPER_FRAME = "left_gripper"
HAND_FRAME = "left_hand"
# A relaxed posture above the table (Baxter's usual "neutral" arm pose).
HOME_Q = np.array([0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0])


class ModelFileError(RuntimeError):
    """A model file is missing or cannot be parsed; the message names the file."""


def _resolve(file, url):
    if file is None:
        return MODELS_DIR / url.split("/", 3)[3]
    return Path(file)


def _scaled_inertia_urdf(path, mass_scale):
    """The URDF text with every link's mass and inertia multiplied by mass_scale."""
    tree = ET.parse(path)
    for inertial in tree.getroot().iter("inertial"):
        m = inertial.find("mass")
        m.set("value", repr(float(m.get("value")) * mass_scale))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key)) * mass_scale))
    return ET.tostring(tree.getroot(), encoding="unicode")


def _add(plant, file, url, what, mass_scale=1.0):
    from pydrake.multibody.parsing import Parser

    if not (np.isfinite(mass_scale) and mass_scale > 0):
        raise ValueError(f"mass_scale: must be a positive number, got {mass_scale}")
    path = _resolve(file, url)
    if not path.is_file():
        raise ModelFileError(f"{what} model file not found: {path} (regenerate it with "
                             "`python scripts/generate_models.py`, or pass an existing file)")
    try:
        ET.parse(path)
    except ET.ParseError as exc:
        raise ModelFileError(f"{what} model file {path} is corrupt: {exc}") from None
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(MODELS_DIR / "package.xml"))
    try:
        if mass_scale != 1.0:
            instances = parser.AddModelsFromString(_scaled_inertia_urdf(path, mass_scale),
                                                   path.suffix.lstrip("."))
        elif file is None:
            instances = parser.AddModels(url=url)
        else:
            instances = parser.AddModels(file_name=str(path))
    except RuntimeError as exc:
        raise ModelFileError(f"{what} model file {path} could not be loaded: "
                             f"{str(exc).splitlines()[0]}") from None
    return instances[0]


def add_baxter_arm(plant, file=None, mass_scale=1.0, payload_kg=0.0):
    """Add the left arm (welded to the world at its mount) to `plant`; its model instance.

    mass_scale multiplies every link's mass and inertia (a deliberately wrong model);
    payload_kg welds a solid sphere of that mass (radius 3 cm) at the gripper point.
    """
    instance = _add(plant, file, ARM_URL, "arm", mass_scale)
    if payload_kg:
        add_payload(plant, instance, payload_kg)
    return instance


def add_arm_and_scene(builder, mass_scale=1.0, payload_kg=0.0, time_step=0.0):
    """A finalised MultibodyPlant (with its SceneGraph) of the arm and the scene in `builder`.

    Returns (plant, scene_graph, arm_instance, scene_instance).
    """
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph

    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    arm = add_baxter_arm(plant, mass_scale=mass_scale, payload_kg=payload_kg)
    scene = add_pick_and_place_scene(plant)
    plant.Finalize()
    return plant, scene_graph, arm, scene


def add_payload(plant, instance, mass, radius=0.03):
    """Weld a solid sphere of `mass` kg, centred at the gripper point, to the hand."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.tree import SpatialInertia

    if not (np.isfinite(mass) and mass > 0):
        raise ValueError(f"payload_kg: must be a positive mass in kg, got {mass}")
    body = plant.AddRigidBody("payload", instance,
                              SpatialInertia.SolidSphereWithMass(mass, radius))
    plant.WeldFrames(plant.GetFrameByName(GRIPPER_FRAME, instance), body.body_frame(),
                     RigidTransform())
    return body


def add_pick_and_place_scene(plant, file=None):
    """Add the table, block, place marker and obstacle (all welded) to `plant`."""
    return _add(plant, file, SCENE_URL, "scene")


def arm_joints(plant, instance):
    """The seven arm joints, S0 ... W2."""
    return [plant.GetJointByName(n, instance) for n in JOINT_NAMES]


def arm_limits(plant, instance):
    """Dict of position, velocity and effort limits of the arm, in joint order."""
    joints = arm_joints(plant, instance)
    act = [plant.get_joint_actuator(plant.GetJointActuatorIndices(instance)[k])
           for k in range(len(joints))]
    return dict(
        lower=np.array([j.position_lower_limits()[0] for j in joints]),
        upper=np.array([j.position_upper_limits()[0] for j in joints]),
        velocity=np.array([j.velocity_upper_limits()[0] for j in joints]),
        effort=np.array([a.effort_limit() for a in act]),
        damping=np.array([j.default_damping() for j in joints]),
    )
