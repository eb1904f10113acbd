"""The arm and scene models against the manufacturer's table (independent references)."""

import dataclasses
import tomllib

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder

from baxter_nash import models
from baxter_nash.models import generate

with open(models.MODELS_DIR / "baxter_left_arm.toml", "rb") as f:
    TABLE = tomllib.load(f)
G = 9.81


@pytest.fixture(scope="module")
def arm_plant():
    plant = MultibodyPlant(0.0)
    arm = models.add_arm_model(plant)
    plant.Finalize()
    return plant, arm


def test_joints_order_limits_damping(arm_plant):
    plant, arm = arm_plant
    assert plant.num_positions() == 7 and plant.num_velocities() == 7
    assert plant.num_actuators() == 7
    assert [j["urdf_name"] for j in TABLE["joint"]] == list(models.ARM.joint_names)
    assert [j["name"] for j in TABLE["joint"]] == list(models.ARM.short_names)
    for k, row in enumerate(TABLE["joint"]):
        joint = plant.GetJointByName(row["urdf_name"], arm)
        assert joint.position_start() == k and joint.velocity_start() == k
        assert joint.position_lower_limits()[0] == pytest.approx(row["lower"], abs=1e-12)
        assert joint.position_upper_limits()[0] == pytest.approx(row["upper"], abs=1e-12)
        assert joint.velocity_upper_limits()[0] == pytest.approx(row["velocity"])
        assert joint.velocity_lower_limits()[0] == pytest.approx(-row["velocity"])
        assert joint.default_damping() == pytest.approx(row["damping"])
        actuator = plant.get_joint_actuator(plant.GetJointActuatorIndices(arm)[k])
        assert actuator.joint().name() == row["urdf_name"]
        assert actuator.effort_limit() == pytest.approx(row["effort"])


def test_link_masses_and_total(arm_plant):
    plant, arm = arm_plant
    for row in TABLE["link"]:
        body = plant.GetBodyByName(row["name"], arm)
        assert body.default_mass() == pytest.approx(row["mass"], rel=1e-12)
        com = body.default_com()
        np.testing.assert_allclose(com, row["com"], atol=1e-12)
    ctx = plant.CreateDefaultContext()
    total = sum(row["mass"] for row in TABLE["link"])
    assert plant.CalcTotalMass(ctx, [arm]) == pytest.approx(total, rel=1e-12)
    assert total == pytest.approx(19.71082, abs=1e-5)


def test_mass_matrix_spd_at_random_configurations(arm_plant):
    plant, arm = arm_plant
    ctx = plant.CreateDefaultContext()
    lim = models.arm_limits(plant, arm)
    rng = np.random.default_rng(7)
    for _ in range(200):
        plant.SetPositions(ctx, rng.uniform(lim["lower"], lim["upper"]))
        M = plant.CalcMassMatrix(ctx)
        assert np.max(np.abs(M - M.T)) <= 1e-12 * np.max(np.abs(M))
        assert np.linalg.eigvalsh(M)[0] > 1e-6


def _rpy(r, p, y):
    cx, sx, cy, sy, cz, sz = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _table_frames_at_zero():
    """World poses of every link frame at q = 0, by hand from the table's origins."""
    poses = {"torso": (np.eye(3), np.zeros(3))}
    m = TABLE["mount"]
    poses["left_arm_mount"] = (_rpy(*m["rpy"]), np.array(m["xyz"]))
    for row in TABLE["joint"] + TABLE["fixed"]:
        R, p = poses[row["parent"]]
        poses[row["child"]] = (R @ _rpy(*row["rpy"]), p + R @ np.array(row["xyz"]))
    return poses


def test_gravity_torques_at_zero_by_hand(arm_plant):
    plant, arm = arm_plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, np.zeros(7))
    tau_g = plant.CalcGravityGeneralizedForces(ctx)
    poses = _table_frames_at_zero()
    order = [j["child"] for j in TABLE["joint"]] + ["left_hand"]
    expected = []
    for k, row in enumerate(TABLE["joint"]):
        R, p = poses[row["child"]]
        axis = R[:, 2]
        distal = order[k:]
        t = 0.0
        for link in TABLE["link"]:
            if link["name"] not in distal:
                continue
            Rl, pl = poses[link["name"]]
            com = pl + Rl @ np.array(link["com"])
            t += axis @ np.cross(com - p, np.array([0, 0, -G * link["mass"]]))
        expected.append(t)
    # S1 (the shoulder pitch) carries the whole outstretched arm: tens of N m.
    assert abs(expected[1]) > 20
    np.testing.assert_allclose(tau_g, expected, rtol=1e-9, atol=1e-9)


def test_inverse_dynamics_controller_builds(arm_plant):
    plant, _ = arm_plant
    builder = DiagramBuilder()
    idc = builder.AddSystem(InverseDynamicsController(
        plant, kp=np.full(7, 100.0), ki=np.zeros(7), kd=np.full(7, 20.0),
        has_reference_acceleration=True))
    assert idc.get_output_port_control().size() == 7


def test_scene_without_collisions_at_home():
    builder = DiagramBuilder()
    plant, sg, arm, scene = models.add_arm_and_scene(builder)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyContextFromRoot(ctx), models.ARM.home)
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(ctx))
    inspector = query.inspector()
    names = {plant.GetBodyByName(n, scene).name() for n in ("table", "block", "obstacle")}
    seen = set()
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(10.0):
        a = plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_A))
        b = plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_B))
        if (a.model_instance() == scene) != (b.model_instance() == scene):
            assert pair.distance > 0.05, (a.name(), b.name(), pair.distance)
            seen.add((a if a.model_instance() == scene else b).name())
    assert names <= seen


def test_committed_models_match_generator(tmp_path):
    generate.write_models(out_dir=tmp_path)
    for name in (generate.ARM_FILE, generate.SCENE_FILE, generate.GRIPPER_FILE,
                 generate.CONTACT_SCENE_FILE):
        assert (tmp_path / name).read_text() == (models.MODELS_DIR / name).read_text(), name


def from_file(path):
    return dataclasses.replace(models.ARM, url=f"file://{path}")


def test_missing_model_file_names_it(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(models.ModelFileError, match="nope.urdf"):
        models.add_arm_model(MultibodyPlant(0.0), arm=from_file(missing))


def test_corrupt_model_file_names_it(tmp_path):
    bad = tmp_path / "broken_arm.urdf"
    bad.write_text((models.MODELS_DIR / "baxter_left_arm.urdf").read_text()[:900])
    with pytest.raises(models.ModelFileError, match="broken_arm.urdf.*corrupt"):
        models.add_arm_model(MultibodyPlant(0.0), arm=from_file(bad))
    wrong = tmp_path / "not_a_robot.urdf"
    wrong.write_text("<robot name='x'><link name='a'/><joint name='j' type='bogus'/></robot>")
    with pytest.raises(models.ModelFileError, match="not_a_robot.urdf"):
        models.add_arm_model(MultibodyPlant(0.0), arm=from_file(wrong))
