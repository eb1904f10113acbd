"""Any arm: the arm slot, and a Franka Panda and a UR5 from example-robot-data (the [arms]
extra), against references built here from the description files and Drake's own
controllers."""

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from baxter_nash import analysis as an
from baxter_nash import diagrams, models
from baxter_nash.analysis import games, paper
from baxter_nash.diagrams import ConfigError, Nash, Scenario
from baxter_nash.diagrams.arm import ArmDeviation, Baxter, Description
from baxter_nash.diagrams.controllers import InverseDynamicsPD, NashIntegral
from baxter_nash.diagrams.scenario import load_scenario_text
from baxter_nash.diagrams.stability.report import stability_report

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ("panda", "ur5")
TOLERANCE_RAD = 0.0087          # the robustness campaigns' tolerance (0.5 deg)


def _extra():
    """example-robot-data's directory; the test fails on CI without it (it is in the
    test extra), and is skipped elsewhere."""
    from baxter_nash.models import arms
    try:
        return arms.data_root()
    except models.ModelFileError:
        if os.environ.get("CI"):
            pytest.fail("example-robot-data is not installed (pip install '.[test]')")
        pytest.skip("example-robot-data is not installed")


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    _extra()
    return request.param


def _source(robot):
    """The description's own URDF, parsed here: {joint: (type, child)}, {link: mass}."""
    import tomllib
    table = tomllib.loads((models.MODELS_DIR / "arms" / f"{robot}.toml").read_text())
    root = ET.parse(_extra() / table["urdf"]).getroot()
    joints = {j.get("name"): (j.get("type"), j.find("child").get("link"))
              for j in root.findall("joint")}
    masses = {k.get("name"): float(k.find("inertial/mass").get("value"))
              for k in root.findall("link") if k.find("inertial") is not None}
    return table, joints, masses


def test_the_arm_model_is_the_description_with_its_arm_joints_actuated(robot):
    table, joints, masses = _source(robot)
    arm = Description(robot=robot).describe()
    plant = MultibodyPlant(0.0)
    instance = models.add_arm_model(plant, arm)
    plant.Finalize()
    revolute = [name for name, (kind, _) in joints.items() if kind == "revolute"]
    assert list(arm.joint_names) == revolute        # every revolute joint, in file order
    assert plant.num_positions() == plant.num_actuators() == len(revolute)
    assert [plant.get_joint_actuator(i).joint().name()
            for i in plant.GetJointActuatorIndices(instance)] == revolute
    # Every body of the file is there with its mass (fingers included, now rigid).
    ctx = plant.CreateDefaultContext()
    total = plant.CalcTotalMass(ctx, [instance])
    assert total == pytest.approx(sum(masses.values()), rel=1e-12)
    for name, mass in masses.items():
        assert plant.GetBodyByName(name, instance).default_mass() == pytest.approx(mass)
    # The root link is welded at the file's mount pose.
    X = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(arm.root_link, instance))
    np.testing.assert_allclose(X.translation(), table["mount_xyz"], atol=1e-15)


def _run(robot, controller, **changes):
    scenario = Scenario(arm=Description(robot=robot), controller=controller, **changes)
    return diagrams.simulate(scenario)


def test_nash_equals_matched_inverse_dynamics_pd_over_the_task(robot, measured):
    """On the arm's own default game the summed Nash gains are per-joint, so Drake's
    InverseDynamicsController with the matched gains tracks identically."""
    nash = _run(robot, Nash())
    pd = _run(robot, InverseDynamicsPD(matched=Nash()))
    assert nash.status.ok and pd.status.ok
    assert nash.t[-1] >= nash.loop.trajectory.end_time     # the whole task
    np.testing.assert_array_equal(nash.t, pd.t)
    gap = float(np.max(np.abs(nash.q - pd.q)))
    measured(f"{robot}: max |q_Nash - q_IDPD matched| over the task (rad)", gap)
    assert gap <= 1e-6
    assert nash.metrics["final_error_max_rad"] < 1e-6


def test_drake_linearisation_equals_A_cl(robot, measured):
    arm = Description(robot=robot).describe()
    report = stability_report(Scenario(arm=Description(robot=robot)), margins=False)
    eq = report["equilibrium"]
    measured(f"{robot}: |A_Drake - A_cl| at the held posture", eq["matrix_difference"])
    assert eq["matrix_difference"] <= 1e-6 and eq["stable"]
    assert eq["posture"] == pytest.approx(list(arm.home_q))
    for row in report["trajectory_taylor"]:
        assert row["matrix_difference"] <= 1e-6, row
    # A_cl of the arm's default game, solved here by the second method.
    game = games.default_game(paper.ALPHA, arm.q11, arm.l11)
    sol = an.solve_nash_care(game, method="lyapunov")
    A_cl = game.A - sum(B @ K for B, K in zip(game.B, sol.K))
    drake = np.array([complex(*z) for z in eq["eigenvalues_drake"]])
    np.testing.assert_allclose(_sorted(drake), _sorted(np.linalg.eigvals(A_cl)), atol=1e-6)


def _sorted(z):
    """By real, then imaginary part, each rounded to 1e-8 (so that rounding cannot swap
    the conjugates of a coincident pair)."""
    return z[np.lexsort((np.round(z.imag, 8), np.round(z.real, 8)))]


@pytest.mark.parametrize("mass_scale,payload_kg", [(0.8, 0.0), (1.2, 1.0)])
def test_nash_integral_holds_at_the_corners_of_the_box(robot, mass_scale, payload_kg,
                                                       measured):
    """The lightest and the heaviest corner of the robustness campaign's box
    (scenarios/<robot>_robustness.yaml, which samples the whole box): the integral design
    ends within the tolerance on every joint."""
    run = _run(robot, NashIntegral(), plant=ArmDeviation(mass_scale=mass_scale,
                                                          payload_kg=payload_kg))
    final = run.metrics["final_error_max_rad"]
    measured(f"{robot} x{mass_scale:g} +{payload_kg:g} kg: NashIntegral final error", final)
    assert run.status.ok and final <= TOLERANCE_RAD


def test_the_papers_preset_is_baxters_and_the_contact_world_needs_a_hand(robot):
    with pytest.raises(ConfigError, match=r"controller.preset: 'paper' .*Baxter"):
        Scenario(arm=Description(robot=robot), controller=Nash(preset="paper")).validate()
    contact = (f"arm: !Description {{robot: {robot}}}\nworld: !Contact {{}}\n"
               "plant_config: {time_step: 0.001}\n")
    if robot == "ur5":
        with pytest.raises(ConfigError, match=r"world: !Contact is invalid on the arm ur5"):
            load_scenario_text(contact)
    else:
        arm = load_scenario_text(contact).arm_description
        assert arm.gripper_frame == "panda_hand" and "panda_leftfinger" not in arm.link_names
    # The unset preset plays the arm's own default game; on Baxter, the paper's.
    panda = Description(robot=robot).describe()
    assert Nash().preset_for(panda) == "default" and Nash().preset_for(models.BAXTER) == "paper"


def test_any_urdf_through_the_urdf_slot(robot, tmp_path):
    table, joints, _ = _source(robot)
    described = Description(robot=robot).describe()
    text = (f"arm: !Urdf\n  file: {_extra() / table['urdf']}\n"
            f"  joints: {list(described.joint_names)}\n  tool_frame: {described.gripper_frame}\n"
            f"  home: {list(described.home_q)}\n  mount_xyz: {table['mount_xyz']}\n"
            f"  packages: {{example-robot-data: {_extra()}}}\n")
    scenario = load_scenario_text(text)
    arm = scenario.arm_description
    assert arm.joint_names == described.joint_names and arm.link_names == described.link_names
    assert arm.integral_levels == (10,) * arm.n_joints           # Baxter's median level
    bad = text.replace(described.joint_names[0], "no_such_joint")
    with pytest.raises(ConfigError, match="no_such_joint"):
        load_scenario_text(bad)


def test_baxters_description_holds_the_papers_weights():
    """The default game on Baxter's per-joint weights is the paper's floored game, and its
    paper preset is the paper's verbatim."""
    b = models.BAXTER
    np.testing.assert_array_equal(b.q11, np.diag(paper.Q11))
    np.testing.assert_array_equal(b.l11, np.diag(paper.L11))
    np.testing.assert_allclose(games.default_game(paper.ALPHA, b.q11, b.l11).Q[0],
                               paper.default_Q(), atol=1e-12)
    assert isinstance(Scenario().arm, Baxter) and Scenario().arm_description is b


def test_baxters_links_are_rethinks_own_description():
    """The project's arm file (baxter_common 1.2.0) against example-robot-data's
    baxter_description: every link the two share has the same mass, centre of mass and
    inertia."""
    import tomllib
    table = tomllib.loads((models.MODELS_DIR / "baxter_left_arm.toml").read_text())
    from baxter_nash.models import baxter_meshes
    rethink = {k.get("name"): k for k in
               ET.parse(_extra() / baxter_meshes.DESCRIPTION).getroot().findall("link")}
    shared = [link for link in table["link"] if link["name"] in rethink]
    assert len(shared) == len(models.BAXTER.joint_names)          # one moving link a joint
    for link in shared:
        inertial = rethink[link["name"]].find("inertial")
        assert float(inertial.find("mass").get("value")) == pytest.approx(link["mass"], abs=1e-12)
        com = [float(x) for x in inertial.find("origin").get("xyz").split()]
        np.testing.assert_allclose(com, link["com"], atol=1e-12)
        for key, value in inertial.find("inertia").attrib.items():
            assert float(value) == pytest.approx(link["inertia"][key], abs=1e-12)


def test_rethinks_joint_springs_are_refused_on_another_arm(robot):
    from baxter_nash.diagrams.controllers import PDGravity
    with pytest.raises(ConfigError, match=r"controller.gains: 'rethink' is invalid on the arm"):
        Scenario(arm=Description(robot=robot), controller=PDGravity()).validate()
    Scenario(arm=Description(robot=robot), controller=PDGravity(gains="matched")).validate()


def test_the_panda_does_the_pick_and_place_with_its_own_hand(measured):
    """The main job on the Panda: its hand (the description's hand and fingers, pads on
    their grasping faces) grasps the block by contact, carries it over the obstacle and
    sets it down on the marker."""
    _extra()
    from baxter_nash.diagrams.scenario import load_scenario
    from baxter_nash.models import arms
    root = ET.parse(arms.data_root() / "robots/panda_description/urdf/panda.urdf").getroot()
    masses = {k.get("name"): float(k.find("inertial/mass").get("value"))
              for k in root.findall("link") if k.find("inertial") is not None}
    run = diagrams.simulate(load_scenario(ROOT / "scenarios" / "panda_pick_and_place.yaml"))
    plant, gripper = run.loop.plant, run.loop.world_parts.gripper
    # The gripper is the description's hand: its bodies' masses are the file's.
    assert plant.CalcTotalMass(plant.CreateDefaultContext(), [gripper]) == pytest.approx(
        masses["panda_hand"] + masses["panda_leftfinger"] + masses["panda_rightfinger"])
    block = run.metrics["block"]
    measured("panda, its own hand: block's distance from the marker (m)",
             block["distance_to_marker_m"])
    assert run.status.ok and block["grasped"] and not block["block_dropped"]
    assert not block["touched_obstacle"] and block["distance_to_marker_m"] < 0.01
