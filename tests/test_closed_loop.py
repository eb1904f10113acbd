"""The Nash-controlled pick-and-place, exact model: the closed loop is exactly linear."""

import numpy as np
import pytest
import scipy.linalg as sla

from baxter_nash import analysis as an
from baxter_nash import diagrams
from baxter_nash import models
from baxter_nash.diagrams import ArmDeviation, Hardware, InverseDynamicsPD, Nash, Scenario
from baxter_nash.systems import SmoothJointTrajectory


@pytest.fixture(scope="module")
def paper_run():
    return diagrams.simulate(Scenario(controller=Nash(preset="paper")))


def game_of(run):
    return run.loop.controller.setup


def linear_prediction(A_cl, e0, t):
    return np.array([sla.expm(A_cl * tk) @ e0 for tk in t])


def test_plan_reaches_targets_and_clears_obstacle():
    plan = diagrams.plan_pick_and_place(20.0)
    traj = plan.trajectory
    assert traj.duration == pytest.approx(20.0)
    assert np.max(plan.target_errors) <= 0.01
    assert plan.obstacle_clearance >= 0.05 and plan.block_clearance >= 0.05
    assert plan.peak_speed_ratio <= 1.0
    # At rest at both ends; C2: velocity and acceleration continuous (finite differences
    # of the analytic derivatives agree, and no jumps across the knots).
    for t in (0.0, traj.end_time):
        _, v, a = traj.eval(t)
        assert np.max(np.abs(v)) == 0.0 and np.max(np.abs(a)) == 0.0
    h = 1e-6
    for t in list(traj.times[1:-1]) + [3.3, 9.1, 15.2]:
        q0, v0, a0 = traj.eval(t - h)
        q1, v1, a1 = traj.eval(t + h)
        np.testing.assert_allclose((q1 - q0) / (2 * h), traj.eval(t)[1], atol=1e-6)
        np.testing.assert_allclose((v1 - v0) / (2 * h), traj.eval(t)[2], atol=1e-5)
        assert np.max(np.abs(a1 - a0)) < 1e-4


def test_error_is_exactly_the_linear_prediction(paper_run):
    r = paper_run
    g = game_of(r)
    pred = linear_prediction(g.solution.A_cl, g.e0, r.t)
    e = r.series["e"]
    assert np.max(np.abs(e[0] - g.e0)) < 1e-12
    assert np.max(np.abs(e - pred)) <= 1e-6
    assert np.max(np.abs(e[:, :7])) > 1e-3       # the run did start with an error
    # The logged error is the true one: e1 = q_des - q of the simulated arm.
    np.testing.assert_allclose(e[:, :7], r.e1, atol=1e-12)


def test_costs_reach_the_game_values(paper_run):
    r = paper_run
    g = game_of(r)
    for i, P in enumerate(g.solution.P):
        value = 0.5 * g.e0 @ P @ g.e0
        assert r.J[-1, i] == pytest.approx(value, rel=1e-6)
    assert max(r.metrics["cost_relative_gap"]) <= 1e-6


def test_final_error_and_torque_is_M_h(paper_run):
    r = paper_run
    assert np.max(np.abs(r.e1[-1])) <= 1e-6
    assert r.metrics["final_error_max_rad"] <= 1e-6
    # At convergence tau = M h = M qdd_des + C q' + g + damping (eq. (6) with e = 0),
    # from the simulated plant's own terms, computed independently of the law.
    loop = r.loop
    plant = loop.plant
    ctx = plant.CreateDefaultContext()
    damping = models.arm_limits(plant, loop.arm)["damping"]
    checked = 0
    for k in np.nonzero(r.t >= 14.0)[0][::50]:
        plant.SetPositionsAndVelocities(ctx, np.concatenate([r.q[k], r.v[k]]))
        _, _, qdd_des = loop.trajectory.eval(r.t[k])
        Mh = (plant.CalcMassMatrix(ctx) @ qdd_des + plant.CalcBiasTerm(ctx)
              - plant.CalcGravityGeneralizedForces(ctx) + damping * r.v[k])
        assert np.max(np.abs(r.tau[k] - Mh)) <= 1e-4 * max(1.0, np.max(np.abs(Mh)))
        checked += 1
    assert checked >= 10


def test_same_trajectories_as_drakes_inverse_dynamics_controller(paper_run):
    """Drake's C++ InverseDynamicsController with kp = K_a + K_b alpha, kd = K_b (the
    gains derived here from the game, independently of the controller class) tracks as
    the Nash law does."""
    r = paper_run
    K = sum(game_of(r).solution.K)
    Ka, Kb = K[:, :7], K[:, 7:]
    assert np.max(np.abs(Ka - np.diag(np.diag(Ka)))) < 1e-10   # diagonal per joint
    assert np.max(np.abs(Kb - np.diag(np.diag(Kb)))) < 1e-10
    alpha = r.scenario.controller.alpha
    kp, kd = np.diag(Ka) + np.diag(Kb) * alpha, np.diag(Kb)
    for controller in (InverseDynamicsPD(kp=kp.tolist(), kd=kd.tolist()),
                       InverseDynamicsPD(matched=Nash(preset="paper"))):
        idc = diagrams.simulate(Scenario(controller=controller))
        np.testing.assert_array_equal(idc.loop.x0, r.loop.x0)
        np.testing.assert_allclose(idc.t, r.t)
        assert np.max(np.abs(idc.q - r.q)) <= 1e-6
        assert idc.metrics["cost_final"] is None


def test_finite_horizon_mode_matches_its_values():
    cfg = Scenario(controller=Nash(preset="default", horizon="finite"), duration=12.0)
    r = diagrams.simulate(cfg)
    dre = game_of(r).solution
    assert isinstance(dre, an.NashDRESolution)
    e0 = game_of(r).e0
    for i, P0 in enumerate(dre.P_at(0.0)):
        assert r.J[-1, i] == pytest.approx(0.5 * e0 @ P0 @ e0, rel=1e-4)
    # The error follows e' = (A - sum_i B_i K_i(t)) e, integrated independently.
    from scipy.integrate import solve_ivp
    g = game_of(r).lq_game
    sol = solve_ivp(lambda t, e: g.closed_loop(dre.K_at(t)) @ e, (0, cfg.duration), e0,
                    t_eval=r.t, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(r.series["e"] - sol.y.T)) <= 1e-6
    # Gains vanish at the horizon's end, unlike the infinite-horizon ones.
    assert np.max(np.abs(dre.K_at(cfg.duration)[0])) == 0.0


def test_three_players_run_exactly():
    cfg = Scenario(controller=Nash(preset="default", n_players=3), duration=20.0)
    r = diagrams.simulate(cfg)
    g = game_of(r)
    assert len(r.u) == 3 and r.J.shape[1] == 3
    pred = linear_prediction(g.solution.A_cl, g.e0, r.t)
    assert np.max(np.abs(r.series["e"] - pred)) <= 1e-6
    for i, P in enumerate(g.solution.P):
        assert r.J[-1, i] == pytest.approx(0.5 * g.e0 @ P @ g.e0, rel=1e-4)


@pytest.mark.parametrize("changes, match", [
    (dict(controller=Nash(preset="bogus")), "controller.preset: 'bogus' is invalid"),
    (dict(controller=Nash(alpha=-1.0)), "controller.alpha: -1.0 is invalid; it must be > 0"),
    (dict(seed=1.5), "seed: 1.5 is invalid"),
    (dict(duration=0.0), "duration: 0.0 is invalid"),
    (dict(duration=-3.0), "duration: -3.0 is invalid"),
    (dict(controller=Nash(horizon="forever")), "controller.horizon: 'forever' is invalid"),
    (dict(controller=Nash(n_players=3)),
     "controller.n_players: 3 is invalid; 3 players exist only for preset 'default'"),
])
def test_bad_config_fails_before_simulating(changes, match):
    cfg = Scenario(**changes)
    with pytest.raises(diagrams.ConfigError, match=match):
        diagrams.simulate(cfg)


def test_trajectory_outside_joint_limits_is_refused():
    q = models.ARM.home
    far = q.copy()
    far[1] = -2.5                                   # S1's lower limit is -2.147
    traj = SmoothJointTrajectory([0.0, 10.0], np.array([q, far]).T)
    with pytest.raises(diagrams.ConfigError, match=r"trajectory: joint S1 reaches -2.1"):
        diagrams.build_closed_loop(Scenario(), trajectory=traj)


def test_metrics_schema(paper_run, tmp_path):
    m = paper_run.metrics
    for key in ("tracking_error_max_rad", "tracking_error_rms_rad", "final_error_rad",
                "peak_torque_nm", "effort_limit_nm", "control_energy_torque_n2m2s",
                "cost_final", "cost_predicted_optimum", "closed_loop_spectral_abscissa",
                "wall_time_s", "real_time_factor", "time_saturated_s", "status", "versions"):
        assert key in m
    assert set(m["peak_torque_nm"]) == set(models.ARM.short_names)
    assert m["closed_loop_spectral_abscissa"]["design"] < 0
    assert m["closed_loop_spectral_abscissa"]["actual"] == m["closed_loop_spectral_abscissa"]["design"]
    assert m["time_saturated_s"] == 0.0 and m["status"]["status"] == "ok"
    assert m["versions"]["drake"].startswith("1.")
    from baxter_nash.diagrams.run.outputs import write_outputs
    paths = write_outputs(paper_run, tmp_path)
    data = np.load(paths[1])
    assert data["q"].shape == paper_run.q.shape and "u2" in data.files


def test_saturation_reports_time_saturated():
    # A model three times too heavy asks for more torque than the limits allow.
    cfg = Scenario(controller=Nash(preset="default"), hardware=Hardware(gravity_compensation="robot", saturation=True),
                   duration=6.0, controller_model=ArmDeviation(mass_scale=3.0),
                   plant=ArmDeviation(mass_scale=3.0))
    r = diagrams.simulate(cfg)
    lim = np.array(list(r.metrics["effort_limit_nm"].values()))
    applied, demanded = r.series["tau_applied"], r.series["tau_demanded"]
    assert np.all(np.abs(applied) <= lim + 1e-9)
    assert np.any(np.abs(demanded) > lim)
    # Drake's Saturation clips exactly at the limits; the time saturated is the
    # measure of the samples where any joint is asked for more than its limit.
    np.testing.assert_allclose(applied, np.clip(demanded, -lim, lim), atol=1e-12)
    clipped = np.any(np.abs(demanded) > lim, axis=1).astype(float)
    expect = float(np.sum(0.5 * (clipped[1:] + clipped[:-1]) * np.diff(r.t)))
    assert r.metrics["time_saturated_s"] == pytest.approx(expect) and expect > 0.0


def test_custom_weights_reproduce_the_paper_preset_and_are_validated():
    paper = Nash(preset="paper").solve(24.0)[1]
    with pytest.warns(an.IndefiniteWeightWarning, match=r"Q\[0\]"):
        mine = Nash(weights=diagrams.GameWeights(allow_indefinite=True)).lq_game()
    mine = an.solve_nash_care(mine)
    for a, b in zip(paper.K, mine.K):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    with pytest.raises(diagrams.ConfigError, match=r"controller.weights.q11/q12/q22: not "
                       r"positive semi-definite.*controller.weights.allow_indefinite"):
        Nash(weights=diagrams.GameWeights()).lq_game()
    with pytest.raises(diagrams.ConfigError,
                       match=r"controller.weights.r22: must be positive definite"):
        Nash(weights=diagrams.GameWeights(r22=-1.0)).lq_game()
    with pytest.raises(diagrams.ConfigError, match=r"controller.weights.l12: .* give 7"):
        Scenario(controller=Nash(weights=diagrams.GameWeights(l12=[1.0]))).validate()
