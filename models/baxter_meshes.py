"""Baxter drawn with Rethink's own meshes: the project's arm model with each link's
cylinders replaced by the visuals of the same link in example-robot-data's
baxter_description (its COLLADA meshes converted to OBJ, thinned to a display grid), the
torso with its pedestal and head. Only the pictures change: links, joints, inertias and
collision shapes are the project's (models/baxter_left_arm.toml). Written once into the
cache (description_urdf.cache_dir) when the [arms] extra is installed.
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from baxter_nash.models import MODELS_DIR, ModelFileError
from baxter_nash.models import collada
from baxter_nash.models.description_urdf import resolve, write_obj, written_once

DESCRIPTION = "robots/baxter_description/urdf/baxter.urdf"
PICTURE_VERSION = 4
DISPLAY_CELL_M = 0.005          # vertices closer than this merge (display only),
DISPLAY_CELLS = 150             # or than the mesh's diagonal over this, if coarser
# Links of Rethink's torso drawn with it: (link, the fixed pose of its joint from the torso).
TORSO_PARTS = (("pedestal", "0 0 0", "0 0 0"), ("head", "0.06 0 0.686", "0 0 0"))


def thinned(triangles, cell=None):
    """The triangles with vertices merged on a grid of `cell` (default: DISPLAY_CELL_M or
    the diagonal over DISPLAY_CELLS, the coarser; each merged vertex at its members'
    mean), degenerate triangles dropped: a mesh for display."""
    corners = triangles.reshape(-1, 3)
    if cell is None:
        diagonal = float(np.linalg.norm(corners.max(axis=0) - corners.min(axis=0)))
        cell = max(DISPLAY_CELL_M, diagonal / DISPLAY_CELLS)
    keys, index = np.unique(np.floor(corners / cell).astype(np.int64), axis=0,
                            return_inverse=True)
    index = index.ravel()
    sums = np.zeros((len(keys), 3))
    np.add.at(sums, index, corners)
    means = sums / np.bincount(index, minlength=len(keys))[:, None]
    faces = index.reshape(-1, 3)
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return means[faces[keep]]


def _rgba(visual, mesh_file):
    color = visual.find("material/color")
    if color is not None:
        return color.get("rgba")
    main = collada.main_color(mesh_file)
    return " ".join(f"{c:.4g}" for c in main) if main else "0.3 0.3 0.3 1"


def _picture_visuals(link, data_root, out_dir, work_dir, origin=None):
    """The Rethink link's mesh visuals as URDF <visual>s with OBJ meshes (others dropped)."""
    out = []
    for k, visual in enumerate(link.findall("visual")):
        mesh = visual.find("geometry/mesh")
        if mesh is None:
            continue
        source = resolve(mesh.get("filename"), {"example-robot-data": data_root}, data_root)
        name = f"{link.get('name')}_{k}.obj"
        write_obj(thinned(collada.read_triangles(source)), work_dir / name)
        xyz, rpy = _composed(visual.find("origin"), origin)
        v = ET.Element("visual", name=f"{link.get('name')}_mesh_{k}")
        ET.SubElement(v, "origin", xyz=xyz, rpy=rpy)
        ET.SubElement(ET.SubElement(v, "geometry"), "mesh", filename=(out_dir / name).as_uri())
        material = ET.SubElement(v, "material", name=f"{link.get('name')}_{k}_colour")
        ET.SubElement(material, "color", rgba=_rgba(visual, source))
        out.append(v)
    return out


def _composed(origin, parent):
    """xyz, rpy of a visual's origin placed in its link's parent frame by `parent` (a
    fixed joint's (xyz, rpy), rotation-free here) or as is."""
    xyz = np.array((origin.get("xyz") if origin is not None else "0 0 0").split(), dtype=float)
    rpy = (origin.get("rpy") if origin is not None else "0 0 0")
    if parent is not None:
        xyz = xyz + np.array(parent[0].split(), dtype=float)
    return " ".join(f"{x:.9g}" for x in xyz), rpy


def _write(data_root, out_dir, work_dir):
    ours = ET.parse(MODELS_DIR / "baxter_left_arm.urdf").getroot()
    rethink = {k.get("name"): k for k in ET.parse(Path(data_root) / DESCRIPTION).getroot()
               .findall("link")}
    for link in ours.findall("link"):
        name = link.get("name")
        pictures = _picture_visuals(rethink[name], data_root, out_dir, work_dir) \
            if name in rethink else []
        if name == "torso":
            for part, xyz, rpy in TORSO_PARTS:
                pictures += _picture_visuals(rethink[part], data_root, out_dir, work_dir,
                                             (xyz, rpy))
        if pictures or name.endswith("_visual"):
            for v in link.findall("visual"):
                link.remove(v)
            for v in pictures:
                link.append(v)
    (work_dir / "baxter_left_arm.urdf").write_text(ET.tostring(ours, encoding="unicode"))


def picture_urdf():
    """The path of the Baxter arm model drawn with Rethink's meshes, or None without the
    [arms] extra."""
    from baxter_nash.models import arms
    try:
        data_root = arms.data_root()
    except ModelFileError:
        return None
    ours = (MODELS_DIR / "baxter_left_arm.urdf").read_bytes()
    key = repr((PICTURE_VERSION, DISPLAY_CELL_M, DISPLAY_CELLS, str(data_root))).encode() + ours
    return written_once("baxter-pictures", key, "baxter_left_arm.urdf",
                        lambda work_dir, out_dir: _write(data_root, out_dir, work_dir))
