"""COLLADA (.dae) meshes read as triangles, for the replay: Drake reads Wavefront OBJ, not
COLLADA, so a description's .dae visuals are converted (models.description_urdf.write_obj).

What is read: every <instance_geometry> of the visual scene, under its nodes' <matrix>,
<translate>, <rotate> and <scale>; each <triangles>, <polylist> or <polygons> primitive
(polygons fanned into triangles) through its VERTEX input's POSITION source; the asset's
<unit meter>. The <up_axis> is ignored, as RViz ignores it: ROS descriptions' meshes are
authored for RViz, and Rethink's Baxter torso is labelled Y_UP with z up in its data
(RethinkRobotics/baxter_common#92). Cameras, lights, normals and texture coordinates are
ignored too.
"""

import re
import xml.etree.ElementTree as ET

import numpy as np

def _strip_namespace(root):
    for e in root.iter():
        e.tag = re.sub(r"^\{.*\}", "", e.tag)
    return root


def _floats(text):
    return np.array((text or "").split(), dtype=float)


def _sources(mesh):
    """{id: (k, stride) array} of a <mesh>'s float sources, <vertices> resolved to their
    POSITION source."""
    out = {}
    for source in mesh.findall("source"):
        values = _floats(source.find("float_array").text)
        stride = int(source.find("technique_common/accessor").get("stride", "1"))
        out[source.get("id")] = values.reshape(-1, stride)
    for vertices in mesh.findall("vertices"):
        position = next(i for i in vertices.findall("input") if i.get("semantic") == "POSITION")
        out[vertices.get("id")] = out[position.get("source").lstrip("#")]
    return out


def _primitive_triangles(primitive, sources):
    """(t, 3, 3) corners of one <triangles>, <polylist> or <polygons>."""
    inputs = primitive.findall("input")
    vertex = next(i for i in inputs if i.get("semantic") == "VERTEX")
    width = 1 + max(int(i.get("offset", "0")) for i in inputs)
    positions = sources[vertex.get("source").lstrip("#")][:, :3]
    offset = int(vertex.get("offset", "0"))
    if primitive.tag == "polygons":
        polygons = [_floats(p.text).astype(int).reshape(-1, width)[:, offset]
                    for p in primitive.findall("p")]
    else:
        index = _floats(primitive.find("p").text).astype(int).reshape(-1, width)[:, offset]
        counts = (_floats(primitive.find("vcount").text).astype(int) if primitive.tag ==
                  "polylist" else np.full(index.size // 3, 3))
        polygons = np.split(index, np.cumsum(counts)[:-1])
    fans = [np.stack([np.full(len(p) - 2, p[0]), p[1:-1], p[2:]], axis=1)
            for p in polygons if len(p) >= 3]
    if not fans:
        return np.zeros((0, 3, 3))
    return positions[np.concatenate(fans)]


def _geometry_triangles(geometry):
    mesh = geometry.find("mesh")
    if mesh is None:
        return np.zeros((0, 3, 3))
    sources = _sources(mesh)
    parts = [_primitive_triangles(p, sources) for p in mesh
             if p.tag in ("triangles", "polylist", "polygons")]
    return np.concatenate(parts) if parts else np.zeros((0, 3, 3))


def _node_transform(node):
    """The 4x4 transform of a node's own <matrix>, <translate>, <rotate>, <scale>, in order."""
    T = np.eye(4)
    for e in node:
        v = _floats(e.text)
        step = np.eye(4)
        if e.tag == "matrix":
            step = v.reshape(4, 4)
        elif e.tag == "translate":
            step[:3, 3] = v
        elif e.tag == "scale":
            step[:3, :3] = np.diag(v)
        elif e.tag == "rotate":
            axis, angle = v[:3] / np.linalg.norm(v[:3]), np.radians(v[3])
            K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]],
                          [-axis[1], axis[0], 0]])
            step[:3, :3] = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
        else:
            continue
        T = T @ step
    return T


def _scene_triangles(node, parent, geometries, out):
    T = parent @ _node_transform(node)
    for instance in node.findall("instance_geometry"):
        tri = geometries[instance.get("url").lstrip("#")]
        out.append(tri @ T[:3, :3].T + T[:3, 3])
    for child in node.findall("node"):
        _scene_triangles(child, T, geometries, out)


def read_triangles(path):
    """(n, 3, 3) triangle corners of a COLLADA file, in metres, in its data's own axes."""
    root = _strip_namespace(ET.parse(path).getroot())
    unit = root.find("asset/unit")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    geometries = {g.get("id"): _geometry_triangles(g)
                  for g in root.iterfind("library_geometries/geometry")}
    scene_url = root.find("scene/instance_visual_scene").get("url").lstrip("#")
    scene = next(s for s in root.iterfind("library_visual_scenes/visual_scene")
                 if s.get("id") == scene_url)
    out = []
    for node in scene.findall("node"):
        _scene_triangles(node, np.eye(4), geometries, out)
    triangles = np.concatenate(out) if out else np.zeros((0, 3, 3))
    return scale * triangles


def main_color(path):
    """The diffuse RGBA of the material covering the most triangles, or None."""
    root = _strip_namespace(ET.parse(path).getroot())
    counts = {}
    for primitive in root.iter():
        if primitive.tag in ("triangles", "polylist", "polygons") and primitive.get("material"):
            counts[primitive.get("material")] = (counts.get(primitive.get("material"), 0)
                                                 + int(primitive.get("count", "0")))
    if not counts:
        return None
    symbol = max(counts, key=counts.get)
    bound = {i.get("symbol"): i.get("target").lstrip("#")
             for i in root.iter("instance_material")}
    material = next((m for m in root.iter("material") if m.get("id") == bound.get(symbol, symbol)),
                    None)
    if material is None:
        return None
    effect_id = material.find("instance_effect").get("url").lstrip("#")
    effect = next((e for e in root.iter("effect") if e.get("id") == effect_id), None)
    color = effect.find(".//diffuse/color") if effect is not None else None
    return tuple(_floats(color.text)) if color is not None else None
