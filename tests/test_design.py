"""NashIntegral designed for an uncertainty box (analysis.box_design, `baxter-nash design`):
the design model against closed forms and Drake's runs, the default design re-derived,
and the default NashIntegral on the ideal arm and the twin against the issue's goals."""

import dataclasses
import re

import numpy as np
import pytest

from baxter_nash import diagrams, models
from baxter_nash.analysis import box_design as bd
from baxter_nash.analysis.error_system import integral_error_system
from baxter_nash.diagrams import ArmDeviation, Hardware, NashIntegral, Scenario, cli
from baxter_nash.diagrams.arm import arm_plant
from baxter_nash.diagrams.loop.closed_loop import scenario_plan
from baxter_nash.diagrams.scenario import apply_overrides
from baxter_nash.diagrams.stability.sampled import linearize_twin
from baxter_nash.diagrams.studies import design as ds
from baxter_nash.diagrams.studies.design_model import corner_model
from baxter_nash.systems import ErrorIntegrator, SmoothJointTrajectory

SDK_TOLERANCE_RAD = np.deg2rad(0.5)         # Baxter's SDK joint position tolerance


@pytest.fixture(scope="module")
def config():
    return ds.load_design("scenarios/design.yaml")


@pytest.fixture(scope="module")
def corners(config):
    return ds.design_models(config)


def _law():
    return arm_plant(ArmDeviation(damping_scale=0.0))[0]


def test_the_design_model_is_the_nominal_error_system_on_the_exact_undamped_arm():
    """Law and arm the same: the linearisation is eqs. (10)-(12) with z, exactly."""
    traj = scenario_plan(Scenario()).trajectory
    n = traj.n
    law = _law()
    c = corner_model("exact", law, law, traj, np.array([0.0, 7.3, 13.1]), 1.0,
                     np.zeros(3 * n), {})
    A0, B0 = integral_error_system(1.0, n)
    for k in range(3):
        np.testing.assert_allclose(c.A[k], A0, atol=1e-6)
        np.testing.assert_allclose(c.B[k], B0, atol=1e-12)
        np.testing.assert_allclose(c.disturbances["model"][k], 0.0, atol=1e-9)


def test_a_mass_error_enters_as_the_input_gain_one_over_the_scale_and_a_gravity_sag():
    """Every mass times s (no damping in either, held still): M_true = s M_nom, so the
    input gain is I / s and the missed acceleration M_true^-1 (s - 1) g_nom."""
    q = models.ARM.home
    s = 1.25
    law = _law()
    arm = arm_plant(ArmDeviation(mass_scale=s, damping_scale=0.0))[0]
    c = corner_model("heavy", law, arm, SmoothJointTrajectory.constant(q), np.array([0.0]),
                     1.0, np.zeros(3 * q.size), {})
    n = q.size
    np.testing.assert_allclose(c.B[0][2 * n:], np.eye(n) / s, atol=1e-10)
    ctx = law.CreateDefaultContext()
    law.SetPositions(ctx, q)
    g = -law.CalcGravityGeneralizedForces(ctx)
    M = law.CalcMassMatrix(ctx)
    np.testing.assert_allclose(c.disturbances["model"][0],
                               np.linalg.solve(s * M, (s - 1.0) * g), rtol=1e-8, atol=1e-9)


def test_the_linear_design_model_predicts_drakes_run_at_the_heaviest_corner(corners, measured):
    """Drake's run of the default NashIntegral on the arm 1.25 times as heavy with 2 kg,
    started at the design's worst initial error, against the corner's linear model: the
    same errors after settling (where the design's RMS and final error are judged), the
    same peaks within 20 % (the first second's 0.05 rad errors are not small)."""
    corner = next(c for c in corners if c.label == ds.corner_label(1.25, 2.0))
    scenario = Scenario(controller=NashIntegral(), plant=ArmDeviation(mass_scale=1.25,
                                                                      payload_kg=2.0))
    loop = diagrams.build_closed_loop(scenario)
    q0 = loop.trajectory.eval(0.0)[0] + scenario.initial_error
    loop.x0 = np.concatenate([q0, np.zeros_like(q0)])
    run = diagrams.run_loop(loop)
    game, sol = NashIntegral().solve()
    r = bd.response(corner, sum(sol.K))
    n = q0.size
    pick = np.array([1.0] + [1.0 if c == "model" else 0.0 for c in r.causes])
    linear = np.array([np.interp(run.t, r.times, (r.states[:, n:2 * n] @ pick)[:, j])
                       for j in range(n)]).T
    settled = run.t >= 5.0          # the window of the RMS after settling
    gap = np.max(np.abs(run.e1[settled] - linear[settled]))
    peak = np.max(np.abs(run.e1[settled]))
    measured("after settling: max |e1 gap| Drake vs linear, Drake's peak |e1| (rad)", [gap, peak])
    assert gap <= 0.15 * peak
    peaks = np.max(np.abs(run.e1), axis=0), np.max(np.abs(linear), axis=0)
    measured("per joint peak |e1|: Drake, linear model (rad)", peaks)
    np.testing.assert_allclose(peaks[1], peaks[0], rtol=0.2)
    final = np.max(np.abs(run.e1[-1]))
    measured("final error: Drake, linear model (rad)", [final, np.max(np.abs(linear[-1]))])
    assert run.status.ok and final <= 1e-4


def test_the_default_nash_integral_is_the_design_of_the_default_box(config, corners, measured):
    """`baxter-nash design`'s search re-derives the shipped default, which meets every
    linear goal at every corner."""
    goals, loop = ds.goals_of(config), ds.loop_of(config.design.twin)
    game = config.design.game
    design, rows = bd.search_shape(game.lq_game(), game.alpha, corners, goals, loop,
                                   bd.DEFAULT_SHAPE)
    assert rows[-1]["levels"] == list(models.BAXTER.integral_levels)
    r_scale, integral_weight = bd.design_of_levels(models.BAXTER.integral_levels)
    np.testing.assert_allclose(design.r_scale, r_scale, rtol=1e-12)
    np.testing.assert_allclose(design.integral_weight, integral_weight, rtol=1e-12)
    latency = design.largest_stable_command_latency_s
    measured("default design: linear model's largest stable command latency (s)", latency)
    assert design.meets and latency >= 2 * config.design.twin.command_latency_s


def test_the_default_nash_integral_holds_the_twin(config, measured):
    """On the twin (link errors 5 %): every joint's RMS after settling within the SDK's
    0.5 deg, peak torque within 90 % of every limit, and Drake's linearisation of the
    sampled loop stable up to a command latency of at least 10 ms."""
    twin = dataclasses.replace(ds.twin_world(config), controller=NashIntegral())
    run = diagrams.simulate(twin)
    rms = run.metrics["tracking_error_rms_after_settling_rad"]
    measured("twin: worst RMS after settling (rad), peak torque / limit",
             [max(rms.values()), run.metrics["peak_torque_fraction_of_limit"]])
    assert run.status.ok and max(rms.values()) <= SDK_TOLERANCE_RAD
    assert run.metrics["peak_torque_fraction_of_limit"] <= 0.9
    margin = linearize_twin(twin)["largest_stable_command_latency_s"]
    measured("twin: largest stable command latency (s)", margin)
    assert margin >= 0.010


def test_the_integrator_stops_only_where_the_torque_is_at_its_limit_and_pushing_on():
    """Conditional integration (systems.ErrorIntegrator): held where |tau| >= limit and
    e1 tau > 0, else z + h e1."""
    h = 0.001
    lim = np.array([1.0, 1.0, 1.0, 1.0])
    system = ErrorIntegrator(lim, h)
    ctx = system.CreateDefaultContext()
    ctx.SetDiscreteState(0, np.array([0.1, 0.2, 0.3, 0.4]))
    e1 = np.array([0.5, 0.5, -0.5, 0.5])
    system.e1.FixValue(ctx, e1)
    system.torque.FixValue(ctx, np.array([1.5, -1.5, -1.0, 0.99]))
    z = system.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).CopyToVector()
    np.testing.assert_allclose(z, [0.1, 0.2 + h * 0.5, 0.3, 0.4 + h * 0.5], rtol=0, atol=1e-15)


def test_anti_windup_keeps_the_integral_of_a_saturated_joint_bounded(measured):
    """A 12 kg payload asks S1 for more than its 100 N m while the arm holds home, on
    hardware that clips at the effort limits: without anti-windup S1's integral grows
    for as long as it is clipped; with it, it stays where the limit was reached."""
    home = SmoothJointTrajectory.constant(models.ARM.home)
    zs = {}
    for anti in (True, False):
        scenario = Scenario(controller=NashIntegral(anti_windup=anti), duration=3.0,
                            plant=ArmDeviation(payload_kg=12.0),
                            hardware=Hardware(control_rate_hz=1000.0, saturation=True))
        loop = diagrams.build_closed_loop(scenario, trajectory=home)
        loop.x0 = np.concatenate([models.ARM.home, np.zeros(models.ARM.n_joints)])
        run = diagrams.run_loop(loop)
        zs[anti] = run.series["e"][:, :models.ARM.n_joints]
        tau = run.series["tau_applied"]
    s1 = list(models.ARM.short_names).index("S1")
    assert np.max(np.abs(tau[:, s1])) == pytest.approx(100.0, rel=1e-9)
    measured("S1's |z| at the end: anti-windup, none (rad s)",
             [abs(zs[True][-1, s1]), abs(zs[False][-1, s1])])
    assert abs(zs[False][-1, s1]) > 10 * abs(zs[True][-1, s1])


@pytest.mark.parametrize("text, match", [
    ("design: {mass_scale: [1.3, 0.8]}\n",
     r"design.mass_scale: \[1.3, 0.8\] is invalid; give \[low, high\]"),
    ("design: {payload_kg: [0, -1]}\n", r"design.payload_kg"),
    ("design: {goals: {torque_fraction: 1.5}}\n", r"design.goals.torque_fraction: 1.5 is invalid"),
])
def test_a_bad_box_is_refused_naming_its_field(tmp_path, capsys, text, match):
    f = tmp_path / "box.yaml"
    f.write_text(text)
    assert cli.main(["design", "--config", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert re.search(match, err), err
    assert not (tmp_path / "out").exists()


def test_the_written_controller_section_is_what_run_reads():
    """design's controller.yaml, given to run as an override, is the designed controller."""
    r_scale, integral_weight = bd.design_of_levels(models.BAXTER.integral_levels)
    designed = NashIntegral(r_scale=list(r_scale), integral_weight=list(integral_weight))
    text = ds.controller_yaml(designed)
    assert text.startswith("controller: !NashIntegral") and "\narm:" not in text
    scenario = apply_overrides(Scenario(), [text])
    assert scenario.controller == designed
    np.testing.assert_array_equal(sum(scenario.controller.solve()[1].K),
                                  sum(NashIntegral().solve()[1].K))
