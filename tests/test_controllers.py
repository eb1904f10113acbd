"""The controllers compared: each against the theory it stands on (independent references)."""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from baxter_nash import analysis as an
from baxter_nash import diagrams
from baxter_nash import models
from baxter_nash.analysis import games, integral_design
from baxter_nash.analysis.alpha_choice import sampled_response
from baxter_nash.diagrams import (ArmDeviation, InverseDynamicsPD, Nash, NashIntegral, PDGravity,
                                  Scenario, TeamLQR)
from baxter_nash.diagrams import cli
from baxter_nash.diagrams.studies import compare
from baxter_nash.diagrams.controllers import pd_gravity
from baxter_nash.systems import SmoothJointTrajectory
from arm_bounds import acceleration_budget

HEAVY = ArmDeviation(mass_scale=1.2, payload_kg=1.0)


@pytest.fixture(scope="module")
def nash_run():
    return diagrams.simulate(Scenario(controller=Nash(preset="paper")))


def test_a_vanishing_integral_weight_gives_back_the_nash_law(nash_run, measured):
    tiny = NashIntegral(game=Nash(preset="paper"), integral_weights=[1e-10, 1e-10], r_scale=1.0)
    game, sol = tiny.solve()
    K = sum(sol.K)
    K_nash = sum(nash_run.loop.controller.setup.solution.K)
    np.testing.assert_allclose(K[:, 7:], K_nash, rtol=1e-3, atol=1e-6)
    assert np.max(np.abs(K[:, :7])) < 1e-3
    run = diagrams.simulate(Scenario(controller=tiny))
    measured("integral weight 1e-10: max |q - q_Nash| (rad)", np.max(np.abs(run.q - nash_run.q)))
    assert np.max(np.abs(run.q - nash_run.q)) <= 1e-5


def test_the_team_lqr_is_pareto_better_than_the_nash_pair(nash_run, measured):
    run = diagrams.simulate(Scenario(controller=TeamLQR(game=Nash(preset="paper"))))
    team_sum, nash_sum = sum(run.metrics["cost_final"]), sum(nash_run.metrics["cost_final"])
    measured("J_1 + J_2: team LQR, Nash", [team_sum, nash_sum])
    assert team_sum <= nash_sum
    # The sum of the players' cost matrices under the team gains is the team's own
    # Riccati solution (a second computation of the same value).
    sol = run.loop.controller.setup.solution
    np.testing.assert_allclose(sum(sol.P), sol.value, rtol=1e-8, atol=1e-10)
    e0 = run.loop.controller.setup.e0
    assert team_sum == pytest.approx(0.5 * e0 @ sol.value @ e0, rel=1e-6)


def test_nash_integral_holds_a_heavier_arm_where_the_paper_law_sags(measured):
    nash = diagrams.simulate(Scenario(controller=Nash(preset="paper"), plant=HEAVY))
    measured("mass x1.2 + 1 kg: Nash's status, final error (rad)",
             [nash.status.status, nash.metrics["final_error_max_rad"]])
    assert nash.metrics["final_error_max_rad"] > 0.1
    held = diagrams.simulate(Scenario(controller=NashIntegral(game=Nash(preset="paper")),
                                      plant=HEAVY))
    assert held.status.ok
    assert max(held.metrics["final_error_rad"].values()) <= 1e-3
    game, sol = held.loop.controller.setup.lq_game, held.loop.controller.setup.solution
    measured("mass x1.2 + 1 kg: NashIntegral's largest final error (rad)",
             max(held.metrics["final_error_rad"].values()))
    measured("its certificate's relative residual", an.certify_nash(game, sol).relative_residual)
    assert game.n == 21 and an.certify_nash(game, sol).ok


def _plant(model):
    p = MultibodyPlant(0.0)
    arm = models.add_baxter_arm(p, mass_scale=model.mass_scale, payload_kg=model.payload_kg)
    p.Finalize()
    return p, arm


def _design_inputs():
    nominal, arm = _plant(ArmDeviation())
    true, _ = _plant(HEAVY)
    cn, ct = nominal.CreateDefaultContext(), true.CreateDefaultContext()
    nominal.SetPositions(cn, models.ARM.home)
    true.SetPositions(ct, models.ARM.home)
    gap = nominal.CalcGravityGeneralizedForces(cn) - true.CalcGravityGeneralizedForces(ct)
    disturbance = np.linalg.solve(true.CalcMassMatrix(ct), -gap)
    return disturbance, acceleration_budget(nominal, arm)


def test_the_integral_design_is_the_one_derived_from_the_arm():
    disturbance, budget = _design_inputs()
    design = integral_design.choose_integral_design(games.paper_game(quiet=True), 1.0,
                                                    disturbance, budget)
    assert (design.r_scale, design.integral_weight) == (integral_design.R_SCALE,
                                                        integral_design.INTEGRAL_WEIGHT)
    s, w, peak, settle, ratio, _ = design.table[-1]
    assert peak <= integral_design.PEAK_ERROR_RAD and settle <= 5.0 and ratio <= 1.0
    # The next gentler design on the grid fails a criterion.
    gentler = [row for row in design.table if row[0] > s]
    assert all(r[2] > integral_design.PEAK_ERROR_RAD or r[3] > 5.0 for r in gentler)


def test_drake_holds_the_heavier_arm_as_the_linear_design_predicts_once_its_gain_error_counts(
        measured):
    """Held at home on the design's heavier arm, Drake's run of NashIntegral settles within
    the design's 5 s; its peak error (0.060 rad) exceeds the design's own prediction
    (0.046, which assumes the commanded acceleration is obtained), and a second linear
    model that also carries the law's input gain error M_true^-1 M_nom reproduces it."""
    home = SmoothJointTrajectory.constant(models.ARM.home)
    loop = diagrams.build_closed_loop(Scenario(controller=NashIntegral(game=Nash(preset="paper")),
                                               plant=HEAVY, duration=15.0), trajectory=home)
    loop.x0 = np.concatenate([models.ARM.home, np.zeros(7)])
    run = diagrams.run_loop(loop)
    worst = np.max(np.abs(run.e1), axis=1)
    outside = np.nonzero(worst > integral_design.SDK_TOLERANCE_RAD)[0]
    measured("Drake: peak error (rad), back within 0.5 deg at (s)",
             [worst.max(), run.t[outside[-1] + 1]])
    assert run.t[outside[-1] + 1] <= integral_design.SETTLE_TIME_S

    disturbance, _ = _design_inputs()
    game, sol = NashIntegral(game=Nash(preset="paper")).solve()
    n, B, K = 7, game.B[0], sum(sol.K)
    gain_error = np.linalg.solve(_mass_matrix_at_home(HEAVY), _mass_matrix_at_home(ArmDeviation()))
    for label, input_gain, low, high in (("exact input", np.eye(n), 1.2, 1.4),
                                         ("with the gain error", gain_error, 0.97, 1.06)):
        M = np.zeros((game.n + 1, game.n + 1))
        M[:game.n, :game.n] = game.A - B @ input_gain @ K
        M[:game.n, game.n] = -B @ disturbance
        _, X = sampled_response(M, np.eye(game.n + 1)[-1], 15.0, 3001)
        peak = np.max(np.abs(X[:, n:2 * n]))
        measured(f"linear model's peak (rad), {label}", peak)
        assert low < worst.max() / peak < high, (worst.max(), peak)


def _mass_matrix_at_home(model):
    p, _ = _plant(model)
    ctx = p.CreateDefaultContext()
    p.SetPositions(ctx, models.ARM.home)
    return p.CalcMassMatrix(ctx)


def test_pd_gravity_is_the_stock_springs_law():
    assert tuple(pd_gravity.RETHINK_STIFFNESS) == (10.0, 15.0, 5.0, 5.0, 3.0, 2.0, 1.5)
    run = diagrams.simulate(Scenario(controller=PDGravity(gains="rethink"), duration=4.0))
    plant = run.loop.plant
    ctx = plant.CreateDefaultContext()
    for k in (50, 200, 350):
        plant.SetPositionsAndVelocities(ctx, np.concatenate([run.q[k], run.v[k]]))
        g = -plant.CalcGravityGeneralizedForces(ctx)
        ref = (np.array(pd_gravity.RETHINK_STIFFNESS) * (run.q_des[k] - run.q[k])
               + 0.1 * (run.v_des[k] - run.v[k]) + g)
        np.testing.assert_allclose(run.tau[k], ref, rtol=1e-9, atol=1e-9)
    matched = PDGravity(gains="matched")
    kp, kd = matched.joint_gains(run.loop.controller_model_with_gravity)
    ctx = run.loop.controller_model_with_gravity.CreateDefaultContext()
    run.loop.controller_model_with_gravity.SetPositions(ctx, models.ARM.home)
    m = np.diag(run.loop.controller_model_with_gravity.CalcMassMatrix(ctx))
    K = sum(Nash().solve(24.0)[1].K)
    np.testing.assert_allclose(kp, m * (np.diag(K[:, :7]) + np.diag(K[:, 7:])), rtol=1e-12)
    np.testing.assert_allclose(kd, m * np.diag(K[:, 7:]), rtol=1e-12)


@pytest.mark.parametrize("text, match", [
    ("controller: !Bogus {}\n", r"controller: unknown type !Bogus"),
    ("controller: !InverseDynamicsPD {}\n", r"controller: InverseDynamicsPD needs kp and kd"),
    ("controller: !InverseDynamicsPD {kp: [1, 2], kd: [1, 2]}\n",
     r"controller.kp: 2 values given; give 7"),
    ("controller: !NashIntegral {integral_weights: [100, -5]}\n",
     r"controller.integral_weights\[1\]: -5.0 is invalid"),
    ("controller: !PDGravity {gains: given, kp: [1, 1, 1, 1, 1, 1, 1], "
     "kd: [1, 1, 1, 1, 1, 1, -1]}\n", r"controller.kd\[6\]: -1.0 is invalid"),
    ("controller: !PDGravity {gains: stiff}\n", r"controller.gains: 'stiff' is invalid"),
    ("controller: !TeamLQR {game: {horizon: finite}}\n", r"controller.game.horizon"),
])
def test_bad_controller_specs_are_refused_naming_the_field(tmp_path, text, match):
    f = tmp_path / "c.yaml"
    f.write_text(text)
    with pytest.raises(diagrams.ConfigError, match=match):
        diagrams.load_scenario(f)


def test_compare_writes_its_table_figures_and_margins(tmp_path, capsys):
    f = tmp_path / "cmp.yaml"
    f.write_text("base:\n  duration: 9.0\n  trajectory_duration: 9.0\n"
                 "  hardware: {control_rate_hz: 1000.0, saturation: true, "
                 "gravity_compensation: robot}\n"
                 "  plant_config: {time_step: 0.001}\n"
                 "controllers:\n  - !Nash {preset: paper}\n"
                 "  - !InverseDynamicsPD\n    matched: {preset: paper}\n")
    out = tmp_path / "out"
    assert cli.main(["compare", "--config", str(f), "--out", str(out), "--no-margins"]) == 0
    capsys.readouterr()
    import csv
    rows = list(csv.DictReader(open(out / "comparison.csv")))
    assert [(r["controller"], r["world"]) for r in rows] == [
        ("Nash", "ideal"), ("InverseDynamicsPD (matched)", "ideal"),
        ("Nash", "twin"), ("InverseDynamicsPD (matched)", "twin")]
    assert set(rows[0]) == set(compare.COLUMNS)
    assert float(rows[0]["final_error_max_rad"]) == pytest.approx(
        float(rows[1]["final_error_max_rad"]), abs=1e-6)
    assert rows[0]["cost_1"] and not rows[1]["cost_1"]
    for name in ("errors_ideal", "errors_twin", "torques_twin", "summary"):
        assert (out / "figures" / f"{name}.png").exists()
    assert "| controller |" in (out / "comparison.md").read_text()
    # The margins of a design: Nash's delay margin is the weakest joint's closed form.
    m = compare.margins_of(Nash(preset="paper"), diagrams.Scenario(), delay=True)
    K = sum(Nash().solve(24.0)[1].K)
    kp, kd = np.diag(K[:, :7]) + np.diag(K[:, 7:]), np.diag(K[:, 7:])
    w = np.sqrt((kd**2 + np.sqrt(kd**4 + 4 * kp**2)) / 2)
    assert m["design_delay_margin_s"] == pytest.approx(min(np.arctan2(kd * w, kp) / w), rel=1e-9)
    # Continuation in steps of 0.0005 from 1.28 keeps S1 inside its limit up to 1.2885
    # and not at 1.289; the adaptive search stops within its tolerance of that edge.
    assert m["mass_scale_max"] == pytest.approx(1.2885, abs=1.5e-3)
    assert m["payload_kg_max_within_sag"] == pytest.approx(0.0142, abs=5e-4)


def test_drakes_idc_linearises_to_the_nash_design_once_its_unused_integral_is_left_out():
    """InverseDynamicsController carries an integral state even with ki = 0; it feeds
    nothing (a zero column of A), so Drake's Linearize of the matched IDC loop, without
    it, has exactly the Nash design's eigenvalues."""
    import dataclasses
    from baxter_nash.analysis import linearization as lin
    from baxter_nash.diagrams.stability import equilibrium as eq
    from baxter_nash.diagrams.controllers import InverseDynamicsPD, Nash
    from baxter_nash.diagrams.scenario import Scenario
    nash = Scenario(controller=Nash(preset="paper"))
    idc = dataclasses.replace(nash, controller=InverseDynamicsPD(matched=Nash(preset="paper")))
    loop, ctx, _ = eq.equilibrium_loop(idc)
    full = lin.linearize_all(loop.diagram, ctx)
    assert full.shape == (21, 21) and lin.feeding_states(full).size == 14
    A_idc, verdict, _ = eq.linearized_loop(idc)
    A_nash, _, _ = eq.linearized_loop(nash)
    assert verdict.stable
    assert lin.eigenvalue_distance(A_idc, A_nash) < 1e-10
    assert np.count_nonzero(np.abs(np.linalg.eigvals(full)) < 1e-12) == 7


def test_drakes_idc_has_the_nash_designs_mass_margin():
    """Followed on the sagging branch (its unused integral drifting there), the matched
    IDC loop loses stability at the same true-arm mass as the Nash loop."""
    from baxter_nash.diagrams.stability import equilibrium as eq
    nash = Scenario(controller=Nash(preset="paper"))
    idc = dataclasses.replace(nash, controller=InverseDynamicsPD(matched=Nash(preset="paper")))
    limits = [eq.margin(lambda v, s=s: eq.with_plant(s, mass_scale=v), 1.0, 64.0, "geometric")
              for s in (nash, idc)]
    assert limits[0][1] and limits[1][1]
    assert limits[1][0] == pytest.approx(limits[0][0], rel=1e-6)


def test_a_stiff_nash_integral_tracks_within_the_sdk_tolerance_on_the_twin(measured):
    """The goal on the twin (every joint's RMS error along the pick-and-place within
    Baxter's 0.5 deg): the stiff NashIntegral of scenarios/compare.yaml reaches it, with a
    certified augmented game and a delay margin above the twin's 5 ms loop delay."""
    cmp = compare.load_comparison("scenarios/compare.yaml")
    stiff = cmp.controllers[cmp.names().index("NashIntegral (stiff)")]
    game, sol = stiff.solve()
    assert an.certify_nash(game, sol).ok
    run = diagrams.simulate(dataclasses.replace(cmp.base, controller=stiff))
    rms = run.metrics["tracking_error_rms_after_settling_rad"]
    measured("stiff NashIntegral on the twin: worst RMS after settling (rad)", max(rms.values()))
    assert run.status.ok and max(rms.values()) < integral_design.SDK_TOLERANCE_RAD, rms
    design = run.loop.controller.design
    from baxter_nash.analysis import sampled
    assert sampled.continuous_delay_margin(design.A, design.B, design.K) > 0.005
