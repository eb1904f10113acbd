"""A robot description's own parallel hand as the contact world's gripper: its hand and
finger bodies with their masses and inertias, its finger joints' origin, axis and stroke,
drawn by its collision meshes, and grasping through pads of contact spheres laid on each
finger's grasping face (the collision box nearest the tool point), as the project's
Baxter gripper does (models.generate). The links and joints take the names the contact
world looks up: gripper_base, left_finger, right_finger, left_finger_joint and
right_finger_joint.
"""

import xml.etree.ElementTree as ET

import numpy as np

from baxter_nash.models import generate
from baxter_nash.models.description_urdf import (convert_collisions, visuals_from_collisions,
                                                 written_once)

HAND_VERSION = 2
DRAKE_NS = "http://drake.mit.edu"
ET.register_namespace("drake", DRAKE_NS)
FINGER_VELOCITY = 0.2          # m/s, each finger's speed limit


def _floats(text, default="0 0 0"):
    return np.array((text or default).split(), dtype=float)


def _grasping_face(finger):
    """(x half-width, z half-height, face y, centre z, thickness along y) of the finger's
    collision box nearest the tool point (the largest z)."""
    boxes = []
    for c in finger.findall("collision"):
        box = c.find("geometry/box")
        if box is not None:
            origin = c.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None)
            boxes.append((xyz, _floats(box.get("size"))))
    xyz, size = max(boxes, key=lambda b: b[0][2])
    return size[0] / 2, size[2] / 2, xyz[1] - size[1] / 2, xyz[2], size[1]


def _pads(name, face, sign):
    hx, hz, face_y, cz, _ = face
    r = generate.PAD_RADIUS
    out = []
    for k, (px, pz) in enumerate([(sx * (hx - r), cz + sz * (hz - r))
                                  for sx in (-1, 1) for sz in (-1, 1)]):
        c = ET.Element("collision", name=f"{name}_pad_{k}")
        ET.SubElement(c, "origin", xyz=f"{px:.9g} {sign * (face_y + r):.9g} {pz:.9g}",
                      rpy="0 0 0")
        ET.SubElement(ET.SubElement(c, "geometry"), "sphere", radius=f"{r:.9g}")
        c.append(ET.fromstring(f'<x xmlns:drake="{DRAKE_NS}">'
                               f'{generate.proximity(generate.MU_PAD)}</x>')[0])
        out.append(c)
    return out


def _finger_link(name, source, face, sign):
    link = ET.Element("link", name=name)
    link.append(source.find("inertial"))
    hx, hz, face_y, cz, thick = face
    v = ET.SubElement(link, "visual")
    ET.SubElement(v, "origin", xyz=f"0 {sign * (face_y + thick / 2):.9g} {cz:.9g}",
                  rpy="0 0 0")
    ET.SubElement(ET.SubElement(v, "geometry"), "box",
                  size=f"{2 * hx:.9g} {thick:.9g} {2 * hz:.9g}")
    ET.SubElement(v, "material", name="finger_grey")
    for pad in _pads(name, face, sign):
        link.append(pad)
    return link


def _finger_joint(name, origin, sign, stroke, force):
    j = ET.Element("joint", name=f"{name}_joint", type="prismatic")
    ET.SubElement(j, "parent", link="gripper_base")
    ET.SubElement(j, "child", link=name)
    ET.SubElement(j, "origin", xyz=origin, rpy="0 0 0")
    ET.SubElement(j, "axis", xyz=f"0 {sign} 0")
    ET.SubElement(j, "limit", lower=f"{stroke[0]:.9g}", upper=f"{stroke[1]:.9g}",
                  effort=f"{force:.9g}", velocity=f"{FINGER_VELOCITY:.9g}")
    ET.SubElement(j, "dynamics", damping=f"{generate.FINGER_DAMPING:.9g}")
    return j


def _transmission(name):
    t = ET.Element("transmission", name=f"{name}_transmission", type="SimpleTransmission")
    ET.SubElement(t, "actuator", name=f"{name}_motor")
    ET.SubElement(t, "joint", name=f"{name}_joint")
    ET.SubElement(t, "mechanicalReduction").text = "1"
    return t


def hand_file(urdf, hand, finger_joint, force_limit, packages, name):
    """The gripper URDF (see the module docstring) of the description `urdf`: its link
    `hand` and the finger moved by `finger_joint` (mirrored for the other finger), each
    finger's force limited to force_limit. Returns (path, stroke)."""
    source = urdf.read_bytes()
    root = ET.fromstring(source)
    links = {k.get("name"): k for k in root.findall("link")}
    joint = next(j for j in root.findall("joint") if j.get("name") == finger_joint)
    limit = joint.find("limit")
    stroke = (float(limit.get("lower")), float(limit.get("upper")))
    finger = links[joint.find("child").get("link")]
    origin = (joint.find("origin").get("xyz") if joint.find("origin") is not None
              else "0 0 0")

    def write(work_dir, out_dir):
        base = ET.Element("link", name="gripper_base")
        base.append(links[hand].find("inertial"))
        for c in links[hand].findall("collision"):
            base.append(c)
        robot = ET.Element("robot", name=f"{name}_hand")
        robot.append(base)
        convert_collisions(robot, packages, urdf.parent, work_dir, out_dir)
        visuals_from_collisions(robot)
        grey = ET.SubElement(robot, "material", name="finger_grey")
        ET.SubElement(grey, "color", rgba="0.6 0.6 0.62 1")
        face = _grasping_face(finger)
        for side, sign in (("left", 1), ("right", -1)):
            robot.append(_finger_link(f"{side}_finger", finger, face, sign))
            robot.append(_finger_joint(f"{side}_finger", origin, sign, stroke, force_limit))
            robot.append(_transmission(f"{side}_finger"))
        (work_dir / "hand.urdf").write_text(ET.tostring(robot, encoding="unicode"))
    key = repr((HAND_VERSION, hand, finger_joint, force_limit, generate.PAD_RADIUS,
                generate.MU_PAD)).encode() + source
    return written_once(f"{name}-hand", key, "hand.urdf", write), stroke
