"""The contact main job's all-C++ reference (diagrams.studies.contact_reference): the main
job's own loop with its two Python systems replaced, moving the block as the main job
does."""

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from baxter_nash.diagrams.run.simulate import run_loop, simulate
from baxter_nash.diagrams.scenario import load_scenario
from baxter_nash.diagrams.studies.contact_reference import (STEP_S, block_position,
                                                            paired_main_job, reference_line,
                                                            reference_loop, replayed_payload)
from baxter_nash.models import generate as scene

PICK = "scenarios/pick_and_place.yaml"


@pytest.fixture(scope="module")
def main_job():
    return simulate(load_scenario(PICK))


@pytest.fixture(scope="module")
def reference(main_job):
    return run_loop(reference_loop(main_job))


def python_systems(diagram):
    """The names of the diagram's systems computed in Python: those whose nearest Drake
    class is LeafSystem itself (the paper's systems subclass Drake's C++ primitives)."""
    def drake_base(system):
        return next(c for c in type(system).__mro__ if c.__module__.startswith("pydrake"))
    return {s.get_name() for s in diagram.GetSystems() if drake_base(s) is LeafSystem}


def test_the_reference_is_the_main_jobs_loop_with_no_python_system(main_job, reference):
    main = main_job.loop.diagram
    assert python_systems(main) == {"known_payload", "contact_monitor"}
    assert python_systems(reference.loop.diagram) == set()
    def names(diagram):      # a SharedPointerSystem's name ends in its address
        return {s.get_name().split("@")[0] for s in diagram.GetSystems()}
    assert names(reference.loop.diagram) - {"replayed_payload"} == names(main) - {
        "known_payload", "contact_monitor", "log_contact_record"}


def test_the_replayed_payload_is_the_gradient_of_the_blocks_potential(main_job):
    """Inside the lift-to-place window the replay holds the block's weight at the grasp
    point: the gradient of m g z_P(q), taken here by central differences of the grasp
    point's height (the system itself uses the point's Jacobian); zero outside it."""
    payload = main_job.loop.diagram.GetSubsystemByName("known_payload")
    replay = replayed_payload(main_job)
    plant, context = payload.plant, payload.plant.CreateDefaultContext()

    def height(q):
        plant.SetPositions(context, q)
        return plant.CalcPointsPositions(context, payload.frame, payload.offset,
                                         plant.world_frame())[2, 0]
    def weight(q):
        gradient = [(height(q + 1e-6 * e) - height(q - 1e-6 * e)) / 2e-6 for e in np.eye(len(q))]
        return scene.BLOCK_MASS * 9.81 * np.array(gradient)
    checked = 0
    for k in range(0, len(main_job.t), 97):
        t, q = main_job.t[k], main_job.q[k]
        tau = replay.value(t).ravel()
        if not payload.start <= t < payload.end:
            assert np.all(tau == 0.0)
            continue
        np.testing.assert_allclose(tau, weight(q), rtol=1e-6, atol=1e-7)
        checked += 1
    assert checked >= 10
    # it steps on at the lift, at the state logged about it, and off at the place
    q = np.array([np.interp(payload.start, main_job.t, c) for c in main_job.q.T])
    np.testing.assert_allclose(replay.value(payload.start).ravel(), weight(q), rtol=1e-6,
                               atol=1e-7)
    assert np.linalg.norm(weight(q)) > 0.1
    assert np.all(replay.value(payload.start - 2 * STEP_S) == 0.0)
    assert np.all(replay.value(payload.end) == 0.0)


def test_the_reference_moves_the_block_as_the_main_job_does(main_job, reference, measured):
    """The same physics: the blocks ended 0.042 mm apart on 2026-12-24 (the main job's
    1.8 mm from the marker); the bound is 0.5 mm, and with the replay zeroed they end
    10.9 mm apart."""
    apart = np.linalg.norm(block_position(reference) - block_position(main_job))
    measured("the reference's block from the main job's at the end [mm]", 1e3 * apart)
    assert reference.status.ok and apart <= 5e-4


def test_the_reference_line_says_both_real_time_factors_and_their_ratio():
    contact = {"real_time_factor": 2.0, "reference": {
        "real_time_factor": 2.74, "final_block_from_main_job_m": 4.2e-5},
        "main_job_over_reference_paired": {"median": 0.715, "pairs": 2}}
    assert reference_line(contact) == (
        "contact main job beside its all-C++ reference: real-time factor 2 against 2.74, "
        "0.715 of it (median of 2 pairs); the reference's block ends 0.042 mm from the "
        "main job's")


@pytest.mark.parametrize("config, pairs, message", [
    ("scenarios/example.yaml", 2, "config: scenarios/example.yaml has world !Welded; the "
                                  "contact reference needs a scenario with world: !Contact"),
    ("scenarios/pick_and_place.yaml", 1, "pairs: 1 is invalid; give at least 2")])
def test_a_main_job_with_nothing_to_compare_is_refused_in_one_line(config, pairs, message):
    with pytest.raises(ValueError) as refused:
        paired_main_job(config, pairs)
    assert str(refused.value) == message


def test_a_main_job_whose_payload_is_unknown_is_refused_in_one_line(tmp_path):
    config = tmp_path / "unknown_payload.yaml"
    config.write_text(open(PICK).read().replace("payload_known: true", "payload_known: false"))
    with pytest.raises(ValueError) as refused:
        paired_main_job(str(config))
    assert str(refused.value) == (
        f"config: {config} has world.grasp.payload_known false; the contact reference "
        "replays the known payload, so give it true")
