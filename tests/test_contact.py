"""The pick-and-place that really picks: gripper, free block, contact (discrete SAP plant)."""

import dataclasses
import json

import numpy as np
import pytest

from baxter_nash import diagrams
from baxter_nash import models
from baxter_nash.diagrams import ArmDeviation, Nash, Scenario
from baxter_nash.diagrams import cli
from baxter_nash.diagrams.stability import equilibrium as eq
from baxter_nash.diagrams.run.simulate import ideal_of
from baxter_nash.models import generate as scene

PICK = "scenarios/pick_and_place.yaml"


@pytest.fixture(scope="module")
def main_job(tmp_path_factory):
    out = tmp_path_factory.mktemp("contact") / "run"
    assert cli.main(["run", "--config", PICK, "--out", str(out)]) == 0
    return out


def test_the_block_is_picked_carried_over_the_obstacle_and_placed(main_job, measured):
    m = json.loads((main_job / "metrics.json").read_text())
    b = m["block"]
    for key in ("distance_to_marker_m", "tilt_deg", "carried_translation_m",
                "carried_rotation_deg", "touched_obstacle", "max_finger_penetration_m"):
        measured(f"main job: block {key}", b[key])
    measured("main job: simulation wall time (s), real-time factor",
             [m["wall_time_s"], m["real_time_factor"]])
    assert m["status"]["status"] == "ok" and m["config"]["world"]["_tag"] == "!Contact"
    assert b["grasped"] and b["lifted"] and not b["block_dropped"]
    assert b["distance_to_marker_m"] <= 0.01 and b["tilt_deg"] <= 5.0
    assert b["carried_translation_m"] <= 0.002 and b["carried_rotation_deg"] <= 2.0
    assert not b["touched_obstacle"]
    assert b["max_finger_penetration_m"] <= 0.001
    # The block was moved by physics: it ends where the arm put it, not where a script
    # would (the final pose is the plant's, the marker's centre is only near it).
    data = np.load(main_job / "timeseries.npz")
    final = data["block_state"][-1, 4:7]
    np.testing.assert_allclose(final, b["final_position_m"])
    assert 0.0 < np.linalg.norm(final[:2] - np.array(scene.PLACE_XY))
    assert final[2] == pytest.approx(scene.TABLE_TOP_Z + scene.BLOCK_SIZE / 2, abs=1e-3)


def _replay_payload(html):
    """The replay's commands: its base64 blocks, decoded."""
    import base64
    import re
    out = b""
    for chunk in re.findall(r"[A-Za-z0-9+/=]{100,}", html):
        try:
            out += base64.b64decode(chunk + "=" * (-len(chunk) % 4))
        except ValueError:
            pass
    return out


def test_the_replay_shows_physics_and_contact_forces(main_job):
    payload = _replay_payload((main_job / "replay.html").read_text())
    assert b"contact_forces" in payload            # Drake's ContactVisualizer's arrows
    assert b"pick_and_place_scene/block" in payload
    assert b"carried_block" not in payload         # no scripted picture of the block


def _pick(**grasp):
    base = diagrams.load_scenario(PICK)
    world = dataclasses.replace(base.world, grasp=dataclasses.replace(base.world.grasp, **grasp))
    return dataclasses.replace(base, world=world)


def test_a_grip_too_weak_drops_the_block_and_says_when_and_where(measured):
    """0.3 N a finger holds at most 2 x 0.8 x 0.3 = 0.48 N of the block's 0.98 N weight."""
    run = diagrams.simulate(dataclasses.replace(_pick(finger_force_n=0.3), duration=9.0))
    b = run.metrics["block"]
    measured("0.3 N grip: dropped at (s), where (m)", [b["dropped_at_s"], b["dropped_at_m"]])
    assert b["grasped"] and b["block_dropped"]
    plan = run.loop.plan
    assert plan.grasp_end <= b["dropped_at_s"] <= plan.release_time
    assert np.linalg.norm(np.array(b["dropped_at_m"][:2]) - np.array(scene.BLOCK_XY)) < 0.05


def test_an_unknown_payload_sags_as_the_stability_prediction_says(measured):
    """Held still in the air after the lift, the arm that does not know the block sags to
    the equilibrium the stability machinery predicts for that payload at that posture."""
    run = diagrams.simulate(dataclasses.replace(
        _pick(payload_known=False, hold_after_lift_s=6.0), duration=14.0))
    times = dict(zip(run.loop.plan.names, run.loop.plan.trajectory.times))
    q_lift = run.loop.plan.trajectory.eval(times["lift"])[0]
    k = int(np.argmin(np.abs(run.t - times["lift (hold)"])))
    sag = run.q[k] - q_lift
    predicted = eq.equilibrium_loop(Scenario(
        controller=Nash(preset="paper"),
        plant=ArmDeviation(with_gripper=True, payload_kg=scene.BLOCK_MASS,
                       payload_offset_m=models.GRIPPER.tcp_offset),
        controller_model=ArmDeviation(with_gripper=True)), q_des=q_lift)[2][:7] - q_lift
    big = np.abs(predicted) > 0.02
    measured("unknown block: sag / predicted sag on the joints sagging over 0.02 rad",
             sag[big] / predicted[big])
    assert big.sum() >= 2
    np.testing.assert_allclose(sag[big], predicted[big], rtol=0.2)
    # Known, the same payload leaves no such sag.
    known = diagrams.simulate(dataclasses.replace(_pick(hold_after_lift_s=6.0), duration=14.0))
    assert np.max(np.abs(known.q[k] - q_lift)) < 0.1 * np.max(np.abs(predicted))


def test_the_contact_world_needs_a_discrete_plant():
    with pytest.raises(diagrams.ConfigError, match="plant_config.time_step: 0.0 is invalid"):
        Scenario(world=diagrams.Contact()).validate()
    with pytest.raises(diagrams.ConfigError, match="grasp.finger_force_n"):
        dataclasses.replace(diagrams.load_scenario(PICK),
                            world=diagrams.Contact(diagrams.Grasp(finger_force_n=-1.0))).validate()


@pytest.mark.parametrize("grasp, message", [
    ({"finger_speed_m_s": 0.0}, r"grasp.finger_speed_m_s: 0.0 is invalid; it must be > 0"),
    ({"finger_speed_m_s": 2.0}, r"grasp.finger_speed_m_s: 2.0 is invalid; it must be at most 1"),
    # (0.04 - (0.025 - 2 x 15 / 2000)) / 0.05 = 0.6 s to close at 5 cm/s
    ({"finger_speed_m_s": 0.05, "dwell_s": 0.5},
     r"grasp.dwell_s: 0.5 is shorter than the fingers' close \(0.6 s at finger_speed_m_s "
     r"0.05\); give dwell_s at least 0.6")])
def test_the_fingers_must_close_within_the_dwell(grasp, message):
    with pytest.raises(diagrams.ConfigError, match=message):
        _pick(**grasp).validate()


def test_the_contact_world_on_the_twin_runs_beside_its_ideal_contact_run(tmp_path, capsys):
    """`run` on the contact world with a hardware section also runs the ideal arm; that
    run keeps the discrete plant its contact needs (a continuous one is refused)."""
    twin = diagrams.load_scenario(PICK)
    ideal = ideal_of(dataclasses.replace(
        twin, hardware=diagrams.Hardware(gravity_compensation="robot", control_rate_hz=1000.0)))
    assert isinstance(ideal.world, diagrams.Contact) and ideal.plant_config.time_step == 0.001
    assert ideal.hardware.is_ideal
    f = tmp_path / "twin_contact.yaml"
    f.write_text(open(PICK).read() + "hardware: {control_rate_hz: 1000.0, gravity_compensation: robot}\nduration: 1.0\n")
    assert cli.main(["run", "--config", str(f), "--no-replay", "--out",
                     str(tmp_path / "o")]) == cli.EXIT_NOT_FINE     # the task: cut short
    capsys.readouterr()
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["ideal"]["block"]["distance_to_marker_m"] == pytest.approx(
        m["block"]["distance_to_marker_m"], abs=1e-3)     # at 1 s the block has not moved


def test_the_papers_law_does_the_task_on_the_twin_consistent_with_its_experiment(measured):
    """The paper's law on paper_experiment_twin.yaml (issue 21): the block grasped, carried
    without turning in the hand, placed within 1 cm, the obstacle untouched; the tracking
    errors bounded but not converging, as the paper reports of its real Baxter (the ideal
    arm's converge to 1e-6 rad)."""
    from baxter_nash.diagrams.scenario import load_scenario
    run = diagrams.simulate(load_scenario("scenarios/paper_experiment_twin.yaml"))
    m = run.metrics
    b = m["block"]
    measured("experiment-consistent twin: block from the marker (m), turned in the hand (deg)",
             [b["distance_to_marker_m"], b["carried_rotation_deg"]])
    final = np.array(list(m["final_error_rad"].values()))
    measured("experiment-consistent twin: final error per joint (rad)", final)
    assert m["status"]["status"] == "ok"
    assert b["grasped"] and not b["block_dropped"] and not b["touched_obstacle"]
    assert b["distance_to_marker_m"] <= 0.01 and b["carried_rotation_deg"] <= 2.0
    assert np.max(np.abs(run.q - run.q_des)) < 0.5
    assert np.all(np.abs(final) > 1e-4)


@pytest.mark.parametrize("gap_mm, touches", [(-2.0, True), (3.0, False), (30.0, False)])
def test_the_first_block_obstacle_contact_is_recorded_at_its_step(gap_mm, touches):
    """The block set beside the obstacle's +y face, `gap_mm` away (negative: into it), on
    the table: the monitor records the first contact at the step where the plant's own
    contact results first hold the block-obstacle pair (read here, pair by pair), and
    never where they do not."""
    from pydrake.math import RigidTransform
    from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
    from baxter_nash.diagrams.run.simulate import make_simulator
    from baxter_nash.systems.contact_monitor import NEVER
    loop = build_closed_loop(diagrams.load_scenario(PICK), log=False)
    plant, scene_instance = loop.plant, loop.world_parts.scene
    block, obstacle = (plant.GetBodyByName(n, scene_instance) for n in ("block", "obstacle"))
    sim = make_simulator(loop)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    y = scene.OBSTACLE_XY[1] + scene.OBSTACLE_SIZE[1] / 2 + scene.BLOCK_SIZE / 2 + gap_mm / 1e3
    z = plant.EvalBodyPoseInWorld(ctx, block).translation()[2]
    plant.SetFreeBodyPose(ctx, block, RigidTransform([scene.OBSTACLE_XY[0], y, z]))
    monitor = loop.diagram.GetSubsystemByName("contact_monitor")
    pair = {int(block.index()), int(obstacle.index())}
    first_seen = None
    sim.Initialize()
    for k in range(1, 21):
        results = plant.get_contact_results_output_port().Eval(plant.GetMyContextFromRoot(
            sim.get_context()))
        infos = [results.point_pair_contact_info(i)
                 for i in range(results.num_point_pair_contacts())]
        bodies = [{int(info.bodyA_index()), int(info.bodyB_index())} for info in infos]
        if first_seen is None and pair in bodies:
            first_seen = sim.get_context().get_time()
        sim.AdvanceTo(k * 1e-3)
    record = monitor.record.Eval(monitor.GetMyContextFromRoot(sim.get_context()))
    assert (first_seen is not None) == touches
    assert record[1] == (first_seen if touches else NEVER)


@pytest.mark.parametrize("speed", [0.1, 0.123, 0.157])
def test_a_finger_meets_the_block_no_deeper_than_its_speed_allows(speed, measured):
    """A discrete step of h finds a closing finger's first contact at most v h deep; it
    then stops within v sqrt(m / k) (its kinetic energy into the pad's stiffness) and the
    squeeze sinks it by at most F / k (the whole force on one sphere): so the deepest
    finger penetration is bounded by the closing speed, at any phase of the step the face
    is crossed at (three speeds, three phases). k: the pad's and the block's point
    stiffnesses in series."""
    scenario = dataclasses.replace(_pick(finger_speed_m_s=speed), duration=4.8).validate()
    run = diagrams.simulate(scenario)
    grasp, h = scenario.world.grasp, scenario.plant_config.time_step
    k = scene.CONTACT_STIFFNESS / 2
    bound = speed * h + speed * np.sqrt(scene.FINGER_MASS / k) + grasp.finger_force_n / k
    depth = run.metrics["block"]["max_finger_penetration_m"]
    measured(f"finger at {speed} m/s: deepest penetration, bound (mm)", [1e3 * depth, 1e3 * bound])
    assert run.loop.plan.grasp_time + grasp.closing_s() < scenario.duration
    assert 0.0 < depth <= bound


def _carry(offset_m, lift_m, slip_at=None):
    """Synthetic poses over a 1 s carry: the tool point rising by lift_m, the block at
    offset_m from it (held) or left on the table (lift_m of 0 for the block)."""
    from pydrake.math import RigidTransform
    t = np.linspace(0.0, 1.0, 101)
    X_WT = [RigidTransform([0.7, 0.5, -0.15 + 0.2 * s]) for s in t]
    X_WB = [RigidTransform([0.7, 0.5 + offset_m, -0.15 + lift_m * s
                            - (0.0 if slip_at is None or s < slip_at else 0.2 * (s - slip_at))])
            for s in t]
    plan = type("Plan", (), {"grasp_end": 0.0, "release_time": 1.0})
    return diagrams.world.contact._carried(t, X_WT, X_WB, plan, drop_distance=0.02)


def test_a_block_held_off_the_grasp_point_and_lifted_counts_as_grasped():
    """In the hand means lifted with the hand, wherever the fingers hold it; beside the
    block means it stays on the table; dropped means it left its place in the hand."""
    beside = _carry(offset_m=0.03, lift_m=0.0)
    off_point = _carry(offset_m=0.03, lift_m=0.2)
    slipped = _carry(offset_m=0.001, lift_m=0.2, slip_at=0.5)
    assert not beside["grasped"]
    assert off_point["grasped"] and not off_point["block_dropped"]
    assert off_point["carried_translation_m"] == pytest.approx(0.0, abs=1e-12)
    assert slipped["grasped"] and slipped["block_dropped"]
    assert slipped["dropped_at_s"] == pytest.approx(0.61)     # 0.2 (s - 0.5) > 0.02 m
