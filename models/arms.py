"""Arms other than the project's Baxter: a robot of example-robot-data (the [arms] extra),
described by a file of models/arms/, or any URDF with its joints named. Each becomes an
ArmDescription whose model is the description's URDF made into an arm model
(`description_urdf`), cached.
"""

import functools
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

from baxter_nash.models import MODELS_DIR, ArmDescription, ModelFileError
from baxter_nash.models.description_urdf import arm_model_file

ARMS_DIR = MODELS_DIR / "arms"
DATA_PACKAGE = "example-robot-data"
# Baxter's per-joint medians of Q11, L11, the third player's weight and NashIntegral's
# design level: an arm given by a bare URDF without them gets these on every joint.
MEDIAN_WEIGHTS = {"q11": 7.0, "l11": 25.0, "q3": 20.0}
MEDIAN_INTEGRAL_LEVEL = 10


def described_robots():
    """The robots `!Description {robot: ...}` offers (the files of models/arms/)."""
    return tuple(sorted(p.stem for p in ARMS_DIR.glob("*.toml")))


def data_root():
    """example-robot-data's directory; ModelFileError naming the extra when absent."""
    from importlib import metadata
    try:
        dist = metadata.distribution(DATA_PACKAGE)
    except metadata.PackageNotFoundError:
        raise ModelFileError("arm: !Description needs the robot descriptions of "
                             "example-robot-data; install the extra with "
                             "`pip install '.[arms]'` (or use !Baxter {} or !Urdf {...})") from None
    return Path(dist.locate_file(f"cmeel.prefix/share/{DATA_PACKAGE}"))


def _links(root, joints):
    """(root link, [(link, com)] of the links with mass moved by the named joints)."""
    children = {j.find("child").get("link"): j for j in root.findall("joint")}
    parents = {j.find("child").get("link"): j.find("parent").get("link")
               for j in root.findall("joint")}
    names = [k.get("name") for k in root.findall("link")]
    base = next(n for n in names if n not in parents)

    def moved(link):
        while link in children:
            if children[link].get("name") in joints:
                return True
            link = parents[link]
        return False

    out = []
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None or not moved(link.get("name")):
            continue
        if float(inertial.find("mass").get("value")) <= 0:
            continue
        origin = inertial.find("origin")
        xyz = (origin.get("xyz") if origin is not None else None) or "0 0 0"
        out.append((link.get("name"), tuple(float(x) for x in xyz.split())))
    return base, out


@functools.lru_cache(maxsize=32)
def urdf_arm(file, joints, tool_frame, home, name="urdf", short_names=None, q11=None,
             l11=None, q3=None, integral_levels=None, mount_xyz=(0.0, 0.0, 0.0),
             mount_rpy=(0.0, 0.0, 0.0), packages=()):
    """The ArmDescription of a URDF with `joints` actuated (see the module docstring;
    every argument hashable, the description cached by them);
    per-joint weights and levels absent are Baxter's medians (MEDIAN_WEIGHTS,
    MEDIAN_INTEGRAL_LEVEL)."""
    model = arm_model_file(file, joints, dict(packages), name)
    root = ET.parse(model).getroot()
    base, links = _links(root, set(joints))
    n = len(joints)
    weights = {k: tuple(float(x) for x in (v if v is not None else [MEDIAN_WEIGHTS[k]] * n))
               for k, v in (("q11", q11), ("l11", l11), ("q3", q3))}
    return ArmDescription(
        name=name, url=model.as_uri(), joint_names=tuple(joints),
        short_names=tuple(short_names or joints), home_q=tuple(float(x) for x in home),
        gripper_frame=tool_frame, instance_name=root.get("name"),
        link_names=tuple(k for k, _ in links), link_coms=tuple(c for _, c in links),
        integral_levels=tuple(int(k) for k in (integral_levels
                                               or [MEDIAN_INTEGRAL_LEVEL] * n)),
        root_link=base, mount=(tuple(mount_xyz), tuple(mount_rpy)),
        packages=tuple(packages), **weights)


def _tcp_offset(urdf, tcp_link):
    """The tool point's offset along its parent's z (a fixed joint's origin)."""
    joint = next(j for j in ET.parse(urdf).getroot().findall("joint")
                 if j.find("child").get("link") == tcp_link)
    return float(joint.find("origin").get("xyz").split()[2])


def _with_hand(arm, table, urdf, packages):
    """`arm` without its hand, which becomes the contact world's gripper."""
    import dataclasses
    from baxter_nash.models import GripperDescription
    from baxter_nash.models.description_hand import hand_file
    g = table["gripper"]
    path, stroke = hand_file(urdf, g["hand_link"], g["finger_joint"], g["force_limit_n"],
                             dict(packages), arm.name)
    model = arm_model_file(urdf, arm.joint_names, dict(packages), arm.name, hand=g["hand_link"])
    root = ET.parse(model).getroot()
    _, links = _links(root, set(arm.joint_names))
    gripper = GripperDescription(url=path.as_uri(), finger_joints=("left_finger_joint",
                                                                   "right_finger_joint"),
                                 tcp_offset=_tcp_offset(urdf, g["tcp_link"]), stroke=stroke,
                                 force_limit=float(g["force_limit_n"]))
    return dataclasses.replace(arm, url=model.as_uri(), gripper_frame=g["hand_link"],
                               link_names=tuple(k for k, _ in links),
                               link_coms=tuple(c for _, c in links), contact_gripper=True,
                               gripper=gripper)


@functools.lru_cache(maxsize=None)
def described_arm(robot, gripper=False):
    """The ArmDescription of example-robot-data's `robot` (a file of models/arms/); with
    gripper, the arm without its hand and the hand as the contact world's gripper
    (ModelFileError when the file describes no gripper)."""
    path = ARMS_DIR / f"{robot}.toml"
    if not path.is_file():
        raise ModelFileError(f"arm.robot: {robot!r} is not described; choose one of "
                             f"{', '.join(described_robots())}")
    with open(path, "rb") as f:
        table = tomllib.load(f)
    root = data_root()
    joints = table["joint"]

    def column(key):
        return tuple(j[key] for j in joints)
    arm = urdf_arm(root / table["urdf"], column("urdf_name"), table["tool_frame"],
                   column("home"), name=robot, short_names=column("name"), q11=column("q11"),
                   l11=column("l11"), q3=column("q3"), integral_levels=column("integral_level"),
                   mount_xyz=tuple(table["mount_xyz"]), mount_rpy=tuple(table["mount_rpy"]),
                   packages=((DATA_PACKAGE, str(root)),))
    if not gripper:
        return arm
    if "gripper" not in table:
        raise ModelFileError(f"world: !Contact is invalid on the arm {robot}: its description "
                             "has no gripper; use world: !Welded {}")
    return _with_hand(arm, table, root / table["urdf"], arm.packages)
