"""Mesh conversion for the pictures: COLLADA and STL read against hand-built files, and
Baxter drawn with Rethink's meshes being the same arm model."""

import struct

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from baxter_nash import models
from baxter_nash.models import baxter_meshes, collada
from baxter_nash.models.description_urdf import stl_triangles, write_obj

from test_arms import _extra

SQUARE_DAE = """<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimetre" meter="0.01"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries><geometry id="sq"><mesh>
    <source id="sq-pos"><float_array id="a" count="12">0 0 0 1 0 0 1 1 0 0 1 0</float_array>
      <technique_common><accessor source="#a" count="4" stride="3"/></technique_common></source>
    <source id="sq-n"><float_array id="b" count="3">0 0 1</float_array>
      <technique_common><accessor source="#b" count="1" stride="3"/></technique_common></source>
    <vertices id="sq-v"><input semantic="POSITION" source="#sq-pos"/></vertices>
    <polylist count="1"><input semantic="VERTEX" source="#sq-v" offset="0"/>
      <input semantic="NORMAL" source="#sq-n" offset="1"/>
      <vcount>4</vcount><p>0 0 1 0 2 0 3 0</p></polylist>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s">
    <node id="outer"><translate>10 0 0</translate>
      <node id="inner"><rotate>0 0 1 90</rotate><instance_geometry url="#sq"/></node>
    </node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


def test_collada_polygons_are_fanned_and_placed_by_their_nodes(tmp_path):
    path = tmp_path / "square.dae"
    path.write_text(SQUARE_DAE)
    tri = collada.read_triangles(path)
    # The square (0,0)-(1,1) cm fanned from its first corner into two triangles, turned
    # 90 degrees about z, then moved 10 cm along x; centimetres to metres; up_axis ignored.
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    corners = (square @ turn.T + [10.0, 0.0, 0.0]) * 0.01
    expected = corners[[[0, 1, 2], [0, 2, 3]]]
    np.testing.assert_allclose(tri, expected, atol=1e-15)


def test_binary_stl_to_obj_keeps_every_triangle(tmp_path):
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0], [0, 1, 0]]],
                   dtype=np.float32)
    data = b"\0" * 80 + struct.pack("<I", 2) + b"".join(
        struct.pack("<3f", 0, 0, 1) + t.tobytes() + b"\0\0" for t in tri)
    stl = tmp_path / "two.stl"
    stl.write_bytes(data)
    np.testing.assert_array_equal(stl_triangles(stl), tri)
    obj = tmp_path / "two.obj"
    write_obj(stl_triangles(stl), obj, scale=(2.0, 2.0, 2.0))
    lines = obj.read_text().splitlines()
    assert sum(ln.startswith("v ") for ln in lines) == 4         # shared corners merged
    assert sum(ln.startswith("f ") for ln in lines) == 2
    assert "v 2 2 0" in lines


def test_thinning_merges_only_within_its_cell():
    rng = np.random.default_rng(3)
    tri = rng.uniform(0.0, 0.1, size=(500, 3, 3))
    fine = baxter_meshes.thinned(tri, cell=1e-9)       # nothing merges
    assert fine.shape == tri.shape
    coarse = baxter_meshes.thinned(tri, cell=0.01)
    assert 0 < len(coarse) < len(tri)
    # One vertex per occupied cell, each the mean of its members: inside that cell.
    corners = tri.reshape(-1, 3)
    cells = {tuple(c) for c in np.floor(corners / 0.01).astype(int)}
    vertices = np.unique(coarse.reshape(-1, 3), axis=0)
    assert len(vertices) <= len(cells)
    assert {tuple(c) for c in np.floor(vertices / 0.01 + 1e-12).astype(int)} <= cells


def test_baxter_drawn_with_rethinks_meshes_is_the_same_arm():
    _extra()
    path = baxter_meshes.picture_urdf()
    assert path is not None and path.is_file()
    plants = []
    for pictures in (False, True):
        plant = MultibodyPlant(0.0)
        models.add_arm_model(plant, models.BAXTER, pictures=pictures)
        plant.Finalize()
        plants.append(plant)
    q = models.BAXTER.home + 0.3
    M = []
    for plant in plants:
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, q)
        M.append(plant.CalcMassMatrix(ctx))
    np.testing.assert_array_equal(M[0], M[1])
    text = path.read_text()
    meshes = [s.split('"')[1] for s in text.split('<mesh filename=')[1:]]
    assert len(meshes) >= len(models.BAXTER.joint_names) + 2      # the links, torso, pedestal
    from urllib.parse import urlparse
    from pathlib import Path
    assert all(Path(urlparse(m).path).is_file() for m in meshes)


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_a_description_is_drawn_by_its_collision_meshes(robot):
    _extra()
    from baxter_nash.diagrams.arm import Description
    arm = Description(robot=robot).describe()
    text = models.model_file(arm.url).read_text()
    assert "<visual" in text and ".dae" not in text.lower() and ".stl" not in text.lower()


def test_a_cache_entry_is_written_once_and_a_failed_write_leaves_nothing(tmp_path, monkeypatch):
    from baxter_nash.models import description_urdf as du
    monkeypatch.setenv("BAXTER_NASH_CACHE", str(tmp_path))
    calls = []

    def write(work_dir, out_dir):
        calls.append(out_dir)
        (work_dir / "x.txt").write_text("ok")
    first = du.written_once("thing", b"key", "x.txt", write)
    again = du.written_once("thing", b"key", "x.txt", write)
    assert first == again and first.read_text() == "ok" and len(calls) == 1

    def broken(work_dir, out_dir):
        (work_dir / "x.txt").write_text("half")
        raise RuntimeError("disk full")
    with pytest.raises(RuntimeError, match="disk full"):
        du.written_once("other", b"key", "x.txt", broken)
    assert sorted(p.name for p in (tmp_path / "arms").iterdir()) == [first.parent.name]
