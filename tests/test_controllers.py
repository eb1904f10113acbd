"""The controllers compared: each against the theory it stands on (independent references)."""

import dataclasses

import numpy as np
import pytest

from baxter_nash import analysis as an
from baxter_nash import diagrams
from baxter_nash import models
from baxter_nash.diagrams import (ArmDeviation, InverseDynamicsPD, Nash, NashIntegral, PDGravity,
                                  Scenario, TeamLQR)
from baxter_nash.diagrams import cli
from baxter_nash.diagrams.studies import compare

HEAVY = ArmDeviation(mass_scale=1.2, payload_kg=1.0)


@pytest.fixture(scope="module")
def nash_run():
    return diagrams.simulate(Scenario(controller=Nash(preset="paper")))


def test_a_vanishing_integral_weight_gives_back_the_nash_law(nash_run, measured):
    tiny = NashIntegral(game=Nash(preset="paper"), r_scale=[1.0], integral_weight=[1e-10],
                        cancel_damping=True)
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


def test_the_paper_law_sags_on_a_heavier_arm_and_nash_integrals_game_is_certified(measured):
    nash = diagrams.simulate(Scenario(controller=Nash(preset="paper"), plant=HEAVY))
    measured("mass x1.2 + 1 kg: Nash's status, final error (rad)",
             [nash.status.status, nash.metrics["final_error_max_rad"]])
    assert nash.metrics["final_error_max_rad"] > 0.1
    game, sol = NashIntegral().solve()
    measured("NashIntegral's certificate: relative residual",
             an.certify_nash(game, sol).relative_residual)
    assert game.n == 21 and an.certify_nash(game, sol).ok


def test_pd_gravity_is_the_stock_springs_law():
    assert models.BAXTER.spring_stiffness == (10.0, 15.0, 5.0, 5.0, 3.0, 2.0, 1.5)
    assert models.BAXTER.spring_damping == (0.1,) * 7
    run = diagrams.simulate(Scenario(controller=PDGravity(gains="rethink"), duration=4.0))
    plant = run.loop.plant
    ctx = plant.CreateDefaultContext()
    for k in (50, 200, 350):
        plant.SetPositionsAndVelocities(ctx, np.concatenate([run.q[k], run.v[k]]))
        g = -plant.CalcGravityGeneralizedForces(ctx)
        ref = (np.array(models.BAXTER.spring_stiffness) * (run.q_des[k] - run.q[k])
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
    ("controller: !NashIntegral {r_scale: [1], integral_weight: [100, -5, 1, 1, 1, 1, 1]}\n",
     r"controller.integral_weight\[1\]: -5.0 is invalid"),
    ("controller: !NashIntegral {r_scale: [1, 2]}\n",
     r"controller.r_scale: \[1.0, 2.0\] is invalid; give one value per joint"),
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


