"""A robot description's URDF made into the arm model Drake simulates: the named joints
actuated, every other movable joint fixed (a hand's fingers ride along as mass), no
world joint (the arm is welded at its mount instead), visuals dropped, collision meshes
Drake cannot read converted to Wavefront OBJ. Written once into a cache directory keyed
by the source file and the choices, so later runs parse it directly.
"""

import hashlib
import os
import re
import shutil
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

CONVERTER_VERSION = 4
DRAKE_MESHES = (".obj", ".vtk", ".gltf")


def cache_dir():
    """$BAXTER_NASH_CACHE/arms, else ~/.cache/baxter-nash/arms."""
    root = os.environ.get("BAXTER_NASH_CACHE")
    return (Path(root) if root else Path.home() / ".cache" / "baxter-nash") / "arms"


def written_once(name, key, filename, write):
    """The file `filename` of the cache directory for `name` and the hash of `key` (bytes):
    when absent, write(work_dir, final_dir) fills a private directory, which is then moved
    into place (a concurrent writer's copy wins; a failed write leaves nothing behind)."""
    out_dir = cache_dir() / f"{name}-{hashlib.sha256(key).hexdigest()[:16]}"
    target = out_dir / filename
    if target.is_file():
        return target
    work_dir = out_dir.with_name(f".{out_dir.name}.{os.getpid()}.tmp")
    shutil.rmtree(work_dir, ignore_errors=True)
    work_dir.mkdir(parents=True)
    try:
        write(work_dir, out_dir)
        try:
            os.replace(work_dir, out_dir)
        except OSError:
            if not target.is_file():        # not another writer's finished copy
                raise
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)
    return target


def resolve(filename, packages, base):
    """The file behind a URDF's mesh filename: package://NAME/rest through `packages`
    ({NAME: directory}), file://path, or a path relative to `base`."""
    m = re.match(r"package://([^/]+)/(.*)", filename)
    if m:
        if m.group(1) not in packages:
            raise FileNotFoundError(f"mesh {filename}: package {m.group(1)!r} is unknown")
        return Path(packages[m.group(1)]) / m.group(2)
    if filename.startswith("file://"):
        return Path(filename[len("file://"):])
    return Path(base) / filename


def stl_triangles(path):
    """(n, 3, 3) triangle corners of a binary or ASCII STL file."""
    data = Path(path).read_bytes()
    if len(data) >= 84:
        count = struct.unpack_from("<I", data, 80)[0]
        if 84 + 50 * count == len(data):
            rows = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                       ("a", "<u2")]), count=count, offset=84)
            return rows["v"].astype(float)
    text = data.decode("ascii", errors="replace")
    values = [float(x) for x in re.findall(r"vertex\s+(\S+)\s+(\S+)\s+(\S+)", text)
              for x in x]
    return np.array(values, dtype=float).reshape(-1, 3, 3)


def write_obj(triangles, path, scale=(1.0, 1.0, 1.0)):
    """The triangles as an OBJ (vertices shared where equal), scaled."""
    corners = triangles.reshape(-1, 3) * np.asarray(scale, dtype=float)
    vertices, index = np.unique(corners, axis=0, return_inverse=True)
    faces = index.reshape(-1, 3) + 1
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += [f"f {a} {b} {c}" for a, b, c in faces if len({a, b, c}) == 3]
    Path(path).write_text("\n".join(lines) + "\n")


def convert_collisions(root, packages, base, work_dir, out_dir):
    """Each collision mesh in a format Drake cannot read replaced by an OBJ written to
    work_dir and named by its path in out_dir (work_dir's final name); a mesh that is
    neither kept nor converted (e.g. COLLADA) is dropped."""
    for link in root.iter("link"):
        for collision in list(link.findall("collision")):
            mesh = collision.find("geometry/mesh")
            if mesh is None:
                continue
            source = resolve(mesh.get("filename"), packages, base)
            scale = [float(s) for s in (mesh.get("scale") or "1 1 1").split()]
            if source.suffix.lower() in DRAKE_MESHES:
                mesh.set("filename", source.resolve().as_uri())
            elif source.suffix.lower() == ".stl" and source.is_file():
                name = f"{link.get('name')}_{len(list(work_dir.iterdir()))}.obj"
                write_obj(stl_triangles(source), work_dir / name, scale)
                mesh.set("filename", (out_dir / name).as_uri())
                mesh.attrib.pop("scale", None)
            else:
                link.remove(collision)


def visuals_from_collisions(root):
    """Each link drawn by its collision shapes, in one colour (the description's own
    visuals are dropped: Drake cannot read their COLLADA files)."""
    for link in root.iter("link"):
        for collision in link.findall("collision"):
            visual = ET.SubElement(link, "visual")
            for child in collision:
                visual.append(child)
            ET.SubElement(visual, "material", name="arm_grey")
    material = ET.Element("material", name="arm_grey")
    ET.SubElement(material, "color", rgba="0.72 0.72 0.74 1")
    root.insert(0, material)


def _drop_world(root):
    """The world link and the joints to it removed: the arm is welded at its mount."""
    for link in [k for k in root.findall("link") if k.get("name") == "world"]:
        root.remove(link)
    for joint in [j for j in root.findall("joint")
                  if j.find("parent") is not None and j.find("parent").get("link") == "world"]:
        root.remove(joint)


def _fix_and_actuate(root, joints):
    """The named joints actuated (one transmission each, effort from its <limit>); every
    other movable joint made fixed; damping kept, other dynamics attributes dropped."""
    found = set()
    for joint in root.findall("joint"):
        name = joint.get("name")
        for child in joint.findall("safety_controller") + joint.findall("calibration"):
            joint.remove(child)
        if name in joints:
            found.add(name)
            dynamics = joint.find("dynamics")
            damping = dynamics.get("damping", "0") if dynamics is not None else "0"
            if dynamics is not None:
                joint.remove(dynamics)
            ET.SubElement(joint, "dynamics", damping=damping)
        elif joint.get("type") not in ("fixed",):
            joint.set("type", "fixed")
            for tag in ("limit", "dynamics", "axis", "mimic"):
                for child in joint.findall(tag):
                    joint.remove(child)
    missing = [j for j in joints if j not in found]
    if missing:
        raise ValueError(f"joints: {missing} are not joints of the description")
    for t in root.findall("transmission"):
        root.remove(t)
    for name in joints:
        t = ET.SubElement(root, "transmission", name=f"{name}_transmission")
        ET.SubElement(t, "type").text = "transmission_interface/SimpleTransmission"
        ET.SubElement(ET.SubElement(t, "joint", name=name), "hardwareInterface").text = \
            "hardware_interface/EffortJointInterface"
        actuator = ET.SubElement(t, "actuator", name=f"{name}_motor")
        ET.SubElement(actuator, "mechanicalReduction").text = "1"


def _strip(root):
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    for tag in ("gazebo", "ros2_control"):
        for child in root.findall(tag):
            root.remove(child)


def _without_hand(root, hand):
    """Every link below `hand` removed with its joints, and `hand` itself left a bare,
    massless frame (where a separately modelled gripper is welded)."""
    children = {}
    for j in root.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)
    below, stack = set(), [hand]
    while stack:
        for j in children.get(stack.pop(), []):
            below.add(j.find("child").get("link"))
            stack.append(j.find("child").get("link"))
            root.remove(j)
    for link in root.findall("link"):
        if link.get("name") in below:
            root.remove(link)
        elif link.get("name") == hand:
            for child in list(link):
                link.remove(child)


def arm_model_file(urdf, joints, packages, name, hand=None):
    """The arm model (see the module docstring) of `urdf` with `joints` actuated (and
    with `hand` a bare frame, everything below it removed): the path of the cached file,
    written now if absent."""
    urdf = Path(urdf)
    source = urdf.read_bytes()

    def write(work_dir, out_dir):
        root = ET.fromstring(source)
        _strip(root)
        _drop_world(root)
        if hand:
            _without_hand(root, hand)
        _fix_and_actuate(root, list(joints))
        convert_collisions(root, packages, urdf.parent, work_dir, out_dir)
        visuals_from_collisions(root)
        (work_dir / "arm.urdf").write_text(ET.tostring(root, encoding="unicode"))
    key = repr((CONVERTER_VERSION, tuple(joints), name, hand)).encode() + source
    return written_once(name, key, "arm.urdf", write)
