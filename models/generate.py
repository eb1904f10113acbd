"""Writes the arm and scene model files from the manufacturer's table.

The table (`baxter_left_arm.toml`, beside this file, copied from the project's
reference data) is the single source; the generated files are committed so that
nothing outside the repository is needed at run time. Regenerate with
`python scripts/generate_models.py`.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from xml.sax.saxutils import quoteattr

HERE = Path(__file__).resolve().parent
TABLE = HERE / "baxter_left_arm.toml"
ARM_FILE = "baxter_left_arm.urdf"
SCENE_FILE = "pick_and_place_scene.urdf"
GRIPPER_FILE = "baxter_electric_gripper.urdf"
CONTACT_SCENE_FILE = "pick_and_place_contact.urdf"

RED = "0.55 0.08 0.08 1"
BLACK = "0.08 0.08 0.08 1"
GREY = "0.35 0.35 0.38 1"

# The pick-and-place scene, in the world (= Baxter's base) frame, metres. Placed in
# front of the left arm within its reach; see tests/test_models.py for the checks.
TABLE_TOP_Z = -0.20
TABLE_CENTER = (0.75, 0.30)
TABLE_SIZE = (0.70, 1.10, 0.04)
BLOCK_SIZE = 0.05
BLOCK_XY = (0.70, 0.55)
PLACE_XY = (0.70, 0.05)
OBSTACLE_XY = (0.70, 0.30)
OBSTACLE_SIZE = (0.20, 0.06, 0.20)

# A parallel-jaw gripper after Rethink's electric gripper (two prismatic fingers moving
# symmetrically across the gripper frame's y axis). Rethink publishes no masses or
# forces for it: these figures are assumptions (README, "A pick-and-place with contact").
# Gripper frame: z is the approach direction (down at the block), fingers close along y.
GRIPPER_BASE_SIZE = (0.05, 0.12, 0.03)        # m, from z = 0 to 0.03
GRIPPER_BASE_MASS = 0.30                      # kg
FINGER_SIZE = (0.02, 0.01, 0.05)              # m (x, thickness along y, length along z)
FINGER_MASS = 0.02                            # kg each
FINGER_Z = 0.055                              # m, finger centre along z (pads 0.03 to 0.08)
FINGER_STROKE = (0.0, 0.045)                  # m, each finger's half-opening (inner face)
FINGER_FORCE_LIMIT = 40.0                     # N, each finger's actuator
FINGER_DAMPING = 5.0                          # N s/m
TCP_Z = 0.07                                  # m, the grasp point (block centre) along z
BLOCK_MASS = 0.10                             # kg (a 5 cm cube of 800 kg/m^3)
# Contact: Drake point contact, stiff enough that the squeeze sinks well under 1 mm.
CONTACT_STIFFNESS = 1.0e5                     # N/m
CONTACT_DISSIPATION = 5.0                     # s/m (Hunt-Crossley)
MU_PAD, MU_BLOCK, MU_TABLE = 1.0, 0.8, 0.6
PAD_RADIUS = 0.002                            # m, the pads' contact spheres
PAD_COLUMNS, PAD_ROWS = 2, 5                  # the spheres across and along each finger's face


def load_table(path=TABLE):
    path = Path(path)
    with open(path, "rb") as f:
        return tomllib.load(f)


def _f(v):
    return " ".join(f"{x:.12g}" for x in v)


def _origin(xyz, rpy=(0.0, 0.0, 0.0)):
    return f'<origin xyz="{_f(xyz)}" rpy="{_f(rpy)}"/>'


def _cylinder(length, radius, z_offset, material, name):
    geom = f'<geometry><cylinder length="{length:.12g}" radius="{radius:.12g}"/></geometry>'
    org = _origin((0.0, 0.0, z_offset))
    return (f'    <visual name="{name}_visual">{org}{geom}'
            f'<material name="{material}"/></visual>\n'
            f'    <collision name="{name}_collision">{org}{geom}</collision>\n')


_TORSO_XML = (
    '    <visual name="torso_visual">' + _origin((-0.04, 0.0, -0.12))
    + '<geometry><box size="0.30 0.34 0.52"/></geometry><material name="baxter_grey"/></visual>\n'
    '    <collision name="torso_collision">' + _origin((-0.04, 0.0, -0.12))
    + '<geometry><box size="0.30 0.34 0.52"/></geometry></collision>\n'
    '    <visual name="pedestal_visual">' + _origin((-0.04, 0.0, -0.68))
    + '<geometry><cylinder length="0.60" radius="0.13"/></geometry>'
    '<material name="baxter_black"/></visual>\n'
    '    <visual name="pedestal_foot_visual">' + _origin((-0.04, 0.0, -0.99))
    + '<geometry><box size="0.70 0.70 0.02"/></geometry><material name="baxter_black"/></visual>\n')


def _inertial_xml(link):
    i = link["inertia"]
    return (f'    <inertial>{_origin(link["com"])}<mass value="{link["mass"]:.12g}"/>'
            f'<inertia ixx="{i["ixx"]:.12g}" ixy="{i["ixy"]:.12g}" '
            f'ixz="{i["ixz"]:.12g}" iyy="{i["iyy"]:.12g}" iyz="{i["iyz"]:.12g}" '
            f'izz="{i["izz"]:.12g}"/></inertial>\n')


def _link_xml(name, inertials, shapes):
    body = [f'  <link name="{name}">\n']
    if name in inertials:
        body.append(_inertial_xml(inertials[name]))
    if name == "torso":
        body.append(_TORSO_XML)
    material = "baxter_black" if name in ("left_wrist", "left_hand") else "baxter_red"
    for k, s in enumerate(shapes.get(name, [])):
        body.append(_cylinder(s["length"], s["radius"], s["z_offset"], material, f"{name}_{k}"))
    body.append("  </link>")
    return "".join(body)


def _joints_xml(table):
    m = table["mount"]
    out = ['  <joint name="torso_to_world" type="fixed"><parent link="world"/>'
           '<child link="torso"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>',
           f'  <joint name="left_torso_arm_mount" type="fixed"><parent link="{m["parent"]}"/>'
           f'<child link="left_arm_mount"/>{_origin(m["xyz"], m["rpy"])}</joint>']
    for j in table["joint"]:
        out.append(
            f'  <joint name="{j["urdf_name"]}" type="revolute"><parent link="{j["parent"]}"/>'
            f'<child link="{j["child"]}"/>{_origin(j["xyz"], j["rpy"])}<axis xyz="0 0 1"/>'
            f'<limit lower="{j["lower"]:.12g}" upper="{j["upper"]:.12g}" '
            f'effort="{j["effort"]:.12g}" velocity="{j["velocity"]:.12g}"/>'
            f'<dynamics damping="{j["damping"]:.12g}"/></joint>')
    for f in table["fixed"]:
        out.append(f'  <joint name="left_{f["name"]}_fixed" type="fixed"><parent link="{f["parent"]}"/>'
                   f'<child link="{f["child"]}"/>{_origin(f["xyz"], f["rpy"])}</joint>')
    for j in table["joint"]:
        out.append(f'  <transmission name="{j["urdf_name"]}_transmission" type="SimpleTransmission">'
                   f'<actuator name="{j["urdf_name"]}_motor"/><joint name="{j["urdf_name"]}"/>'
                   '<mechanicalReduction>1</mechanicalReduction></transmission>')
    return out


def arm_urdf(table) -> str:
    """URDF of Baxter's left arm on a simple torso and pedestal, welded to the world."""
    shapes = {}
    for s in table["shape"]:
        shapes.setdefault(s["link"], []).append(s)
    inertials = {link["name"]: link for link in table["link"]}
    links = ["torso", "left_arm_mount"] + [j["child"] for j in table["joint"]]
    links += [f["child"] for f in table["fixed"]]
    out = ['<?xml version="1.0"?>',
           "<!-- Generated by models/generate.py from baxter_left_arm.toml "
           "(baxter_description 1.2.0, BSD-3-Clause, Rethink Robotics). Do not edit. -->",
           '<robot name="baxter_left_arm">',
           f'  <material name="baxter_red"><color rgba="{RED}"/></material>',
           f'  <material name="baxter_black"><color rgba="{BLACK}"/></material>',
           f'  <material name="baxter_grey"><color rgba="{GREY}"/></material>']
    out += [_link_xml(name, inertials, shapes) for name in links]
    out += _joints_xml(table)
    out.append("</robot>\n")
    return "\n".join(out)


def _scene_link(name, size, rgba, collision="", inertial=""):
    """A URDF link of one box (its frame at the box's centre)."""
    geom = f'<geometry><box size="{_f(size)}"/></geometry>'
    return (f'  <link name={quoteattr(name)}>{inertial}<visual name="{name}_visual">{geom}'
            f'<material name="{name}_colour"><color rgba="{rgba}"/></material></visual>'
            f'{collision}</link>\n')


def _weld(name, pose):
    return (f'  <joint name="{name}_weld" type="fixed"><parent link="world"/>'
            f'<child link="{name}"/>{_origin(pose)}</joint>\n')


def _fixed_boxes():
    """(name, size, centre, rgba, collides) of the table, the place marker and the obstacle."""
    tx, ty = TABLE_CENTER
    top = TABLE_TOP_Z
    return [
        ("table", TABLE_SIZE, (tx, ty, top - TABLE_SIZE[2] / 2), "0.55 0.42 0.30 1", True),
        ("place_marker", (0.09, 0.09, 0.002), (PLACE_XY[0], PLACE_XY[1], top + 0.001),
         "0.15 0.6 0.2 1", False),
        ("obstacle", OBSTACLE_SIZE, (OBSTACLE_XY[0], OBSTACLE_XY[1], top + OBSTACLE_SIZE[2] / 2),
         "0.25 0.35 0.7 1", True),
    ]


def _block_box(last):
    """The block at its pick pose: (name, size, centre, rgba, last)."""
    return ("block", (BLOCK_SIZE,) * 3, (BLOCK_XY[0], BLOCK_XY[1], TABLE_TOP_Z + BLOCK_SIZE / 2),
            "0.95 0.75 0.1 1", last)


def block_pick_pose():
    """The block's centre at its pick pose (the contact scene's free block starts there)."""
    return _block_box(None)[2]


def _urdf(body):
    return ('<?xml version="1.0"?>\n<!-- Generated by models/generate.py. Do not edit. -->\n'
            '<robot name="pick_and_place_scene" xmlns:drake="http://drake.mit.edu">\n'
            + body + "</robot>\n")


def _collision(name, size, properties=""):
    return (f'<collision name="{name}_collision"><geometry><box size="{_f(size)}"/></geometry>'
            f'{properties}</collision>')


def scene_urdf() -> str:
    """URDF of the scene: table, block (to pick), place marker and obstacle, all welded.

    The block is welded at its pick pose: the arm does not push it; replays move its
    picture with the gripper between grasp and release. (URDF, not SDFormat: Drake
    parses it in 2 ms where SDFormat takes 65 ms, and every closed loop parses it.)
    """
    items = _fixed_boxes() + [_block_box(True)]
    body = "".join(_scene_link(name, size, rgba, _collision(name, size) if collides else "")
                   for name, size, _, rgba, collides in items)
    return _urdf(body + "".join(_weld(name, pose) for name, _, pose, _, _ in items))


def contact_scene_urdf() -> str:
    """URDF of the contact world: table, marker and obstacle welded, the block free (a
    link without a joint; its pick pose is set as its default by the loader)."""
    body = "".join(_scene_link(name, size, rgba,
                               _collision(name, size, proximity(MU_TABLE)) if collides else "")
                   for name, size, _, rgba, collides in _fixed_boxes())
    name, size, _, rgba, _ = _block_box(None)
    inertial = f"<inertial>{_box_inertia(BLOCK_MASS, size)}</inertial>"
    body += _scene_link(name, size, rgba, _collision(name, size, proximity(MU_BLOCK)), inertial)
    return _urdf(body + "".join(_weld(name, pose) for name, _, pose, _, _ in _fixed_boxes()))


def write_models(table_path=TABLE, out_dir=HERE):
    """Regenerate the committed model files; returns the paths written."""
    table = load_table(table_path)
    out_dir = Path(out_dir)
    files = {ARM_FILE: arm_urdf(table), SCENE_FILE: scene_urdf(), GRIPPER_FILE: gripper_urdf(),
             CONTACT_SCENE_FILE: contact_scene_urdf()}
    for name, text in files.items():
        (out_dir / name).write_text(text)
    return [out_dir / n for n in files]


def proximity(mu, tag_style="urdf"):
    values = (("mu_dynamic", mu), ("mu_static", mu),
              ("point_contact_stiffness", CONTACT_STIFFNESS),
              ("hunt_crossley_dissipation", CONTACT_DISSIPATION))
    if tag_style == "urdf":
        inner = "".join(f'<drake:{k} value="{v:.12g}"/>' for k, v in values)
    else:
        inner = "".join(f"<drake:{k}>{v:.12g}</drake:{k}>" for k, v in values)
    return f"<drake:proximity_properties>{inner}</drake:proximity_properties>"


def _box_moments(mass, size):
    """(Ixx, Iyy, Izz) of a solid box about its centre."""
    x, y, z = size
    return mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12


def _box_inertia(mass, size):
    ixx, iyy, izz = _box_moments(mass, size)
    return (f'<mass value="{mass:.12g}"/><inertia ixx="{ixx:.12g}" ixy="0" ixz="0" '
            f'iyy="{iyy:.12g}" iyz="0" izz="{izz:.12g}"/>')


def _spread(half, count):
    """count evenly spaced points from -half to half."""
    return [-half + 2.0 * half * k / (count - 1) for k in range(count)]


def _pad_spheres(name, sign):
    """A finger's pad for contact: a grid of spheres (PAD_COLUMNS across, PAD_ROWS along
    the finger) whose surfaces lie on its inner face, so that whatever part of the face an
    object meets holds it at several points spread both ways: it resists twisting about
    the grasp axis too, even when a column alone touches."""
    x, _, z = FINGER_SIZE
    out = []
    for k, (px, pz) in enumerate([(a, b) for a in _spread(x / 2 - PAD_RADIUS, PAD_COLUMNS)
                                  for b in _spread(z / 2 - PAD_RADIUS, PAD_ROWS)]):
        org = _origin((px, sign * PAD_RADIUS, pz))
        out.append(f'<collision name="{name}_pad_{k}">{org}<geometry><sphere radius='
                   f'"{PAD_RADIUS:.12g}"/></geometry>{proximity(MU_PAD)}</collision>')
    return "".join(out)


def _finger(side, sign):
    """One finger: a prismatic joint along sign * y, its pad's inner face at q."""
    name = f"{side}_finger"
    half = FINGER_SIZE[1] / 2
    geom = f'<geometry><box size="{_f(FINGER_SIZE)}"/></geometry>'
    org = _origin((0.0, sign * half, 0.0))
    return (f'  <link name="{name}"><inertial>{org}{_box_inertia(FINGER_MASS, FINGER_SIZE)}'
            f'</inertial><visual>{org}{geom}<material name="finger_grey"/></visual>'
            f'{_pad_spheres(name, sign)}</link>\n'
            f'  <joint name="{name}_joint" type="prismatic"><parent link="gripper_base"/>'
            f'<child link="{name}"/>{_origin((0.0, 0.0, FINGER_Z))}'
            f'<axis xyz="0 {sign} 0"/><limit lower="{FINGER_STROKE[0]:.12g}" '
            f'upper="{FINGER_STROKE[1]:.12g}" effort="{FINGER_FORCE_LIMIT:.12g}" velocity="0.3"/>'
            f'<dynamics damping="{FINGER_DAMPING:.12g}"/></joint>\n'
            f'  <transmission name="{name}_transmission" type="SimpleTransmission"><actuator '
            f'name="{name}_motor"/><joint name="{name}_joint"/><mechanicalReduction>1'
            f'</mechanicalReduction></transmission>\n')


def gripper_urdf() -> str:
    """URDF of the parallel-jaw gripper (welded to the arm's gripper frame by the loader)."""
    base_org = _origin((0.0, 0.0, GRIPPER_BASE_SIZE[2] / 2))
    geom = f'<geometry><box size="{_f(GRIPPER_BASE_SIZE)}"/></geometry>'
    return ('<?xml version="1.0"?>\n<!-- Generated by models/generate.py. Do not edit. -->\n'
            '<robot name="baxter_electric_gripper" xmlns:drake="http://drake.mit.edu">\n'
            f'  <material name="gripper_black"><color rgba="{BLACK}"/></material>\n'
            '  <material name="finger_grey"><color rgba="0.6 0.6 0.62 1"/></material>\n'
            f'  <link name="gripper_base"><inertial>{base_org}'
            f'{_box_inertia(GRIPPER_BASE_MASS, GRIPPER_BASE_SIZE)}</inertial><visual>{base_org}'
            f'{geom}<material name="gripper_black"/></visual><collision name="gripper_base">'
            f'{base_org}{geom}</collision></link>\n'
            + _finger("left", 1) + _finger("right", -1) + "</robot>\n")
