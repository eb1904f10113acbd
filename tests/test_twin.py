"""The experimental twin: each effect in the right direction and of the right size, against
independent references (the ideal run, zero-order-hold theory, the encoder step, closed
forms, the stability report's equilibria, the exact discretisation)."""

import dataclasses
import json

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlantConfig

from baxter_nash import diagrams
from baxter_nash import models
from baxter_nash.analysis import linearization as lin
from baxter_nash.analysis import sampled
from baxter_nash.diagrams import ArmDeviation, Hardware, Nash, Scenario
from baxter_nash.diagrams import cli
from baxter_nash.diagrams.stability import equilibrium as eq
from baxter_nash.diagrams.stability import sampled as ss
from baxter_nash.systems import SmoothJointTrajectory


def discrete(step):
    return MultibodyPlantConfig(time_step=step, discrete_contact_approximation="lagged",
                                use_sampled_output_ports=False)


HOME = SmoothJointTrajectory.constant(models.ARM.home)


def hold(scenario, x0=None):
    """Run the scenario's loop holding the home posture (from x0 if given)."""
    loop = diagrams.build_closed_loop(scenario, trajectory=HOME)
    if x0 is not None:
        loop.x0 = np.asarray(x0, dtype=float)
    return diagrams.run_loop(loop)


def test_every_effect_off_reproduces_the_ideal_run(measured):
    ideal = diagrams.simulate(Scenario(duration=8.0))
    for hw in (Hardware(gravity_compensation="robot"), Hardware(gravity_compensation="suppressed")):
        twin = diagrams.simulate(Scenario(duration=8.0, hardware=hw))
        np.testing.assert_array_equal(twin.t, ideal.t)
        measured(f"max |q_twin - q_ideal| (rad), compensation {hw.gravity_compensation}",
                 np.max(np.abs(twin.q - ideal.q)))
        assert np.max(np.abs(twin.q - ideal.q)) <= 1e-8
    # With the robot's compensation the controller's own command leaves g out: what it
    # commands plus g(q) of the true arm is the ideal law's torque.
    assert np.max(np.abs(twin.metrics["peak_torque_nm"]["S1"]
                         - ideal.metrics["peak_torque_nm"]["S1"])) <= 1e-6


def test_zero_order_hold_converges_at_first_order(measured):
    """A held command errs by O(h): halving the period halves the distance to the
    continuous run (the order a zero-order hold predicts). Without joint damping: W2
    damps itself within 0.86 ms (M/d), so with damping the first-order regime starts
    only below that period (the README's table shows the damped arm at 1 kHz)."""
    undamped = ArmDeviation(damping_scale=0.0)
    base = Scenario(duration=3.0, trajectory_duration=9.0, plant=undamped,
                    controller_model=undamped)
    ref = diagrams.simulate(base)
    errs = []
    for rate in (125.0, 250.0, 500.0):
        run = diagrams.simulate(dataclasses.replace(base, hardware=Hardware(gravity_compensation="robot", control_rate_hz=rate)))
        errs.append(np.max(np.abs(run.q - ref.q)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    measured("max |q_held - q_continuous| at 125, 250, 500 Hz (rad)", errs)
    measured("observed orders", orders)
    assert np.all(np.abs(orders - 1.0) < 0.15), (errs, orders)


def test_encoders_report_whole_ticks_below_the_true_position(measured):
    ticks = 4096
    hw = Hardware(gravity_compensation="robot", control_rate_hz=1000.0, sensor_rate_hz=1000.0, encoder_ticks=ticks)
    run = diagrams.simulate(Scenario(duration=0.5, log_period=0.001, hardware=hw,
                                     plant_config=discrete(0.001)))
    step = 2 * np.pi / ticks
    q_meas = run.series["measured_state"][:, :7]     # every sample, the first included
    counts = q_meas / step
    measured("max distance of a reading from a whole tick (ticks)",
             np.max(np.abs(counts - np.round(counts))))
    assert np.max(np.abs(counts - np.round(counts))) < 1e-9
    # RotaryEncoders floors: the first reading is the start rounded down, every later one
    # the true position of the sample before (the sensor read), rounded down.
    assert np.all(run.q[0] - q_meas[0] >= -1e-12) and np.all(run.q[0] - q_meas[0] < step)
    below = run.q[:-1] - q_meas[1:]
    assert np.all(below >= -1e-12) and np.all(below < step)


def test_noise_acts_before_the_encoders(measured):
    """With noise, backlash and encoders (the twin's chain), every logged reading is still
    a whole tick, and the noise makes a resting joint's reading jitter across ticks."""
    ticks = 16384
    hw = Hardware(gravity_compensation="robot", control_rate_hz=1000.0, sensor_rate_hz=1000.0,
                  encoder_ticks=ticks, position_noise_rad=2e-4, backlash_rad=[0.0017] * 7,
                  velocity_filter_hz=40.0)
    run = hold(Scenario(duration=1.0, log_period=0.001, seed=5, hardware=hw,
                        plant_config=discrete(0.001)),
               x0=np.concatenate([models.ARM.home, np.zeros(7)]))
    counts = run.series["measured_state"][:, :7] / (2 * np.pi / ticks)
    off = np.max(np.abs(counts - np.round(counts)))
    measured("max distance of a reading from a whole tick, with noise (ticks)", off)
    assert off < 1e-9
    distinct = [len(np.unique(np.round(counts[:, k]))) for k in range(7)]
    measured("distinct ticks read per joint over 1 s at rest", distinct)
    assert min(distinct) >= 3          # sigma = 0.52 ticks: the reading crosses ticks


def _noise_floor(sigma):
    hw = Hardware(gravity_compensation="robot", control_rate_hz=1000.0, sensor_rate_hz=1000.0, position_noise_rad=sigma,
                  velocity_filter_hz=40.0)
    run = hold(Scenario(duration=6.0, seed=3, hardware=hw, plant_config=discrete(0.001)),
               x0=np.concatenate([models.ARM.home, np.zeros(7)]))
    window = run.t >= 2.0
    e1 = run.e1[window]
    return float(np.sqrt(np.mean((e1 - e1.mean(axis=0)) ** 2)))


def test_noise_raises_the_error_floor_as_its_sigma(measured):
    """The error about its mean while holding grows as sigma (the loop is linear in the
    noise; unfiltered, the velocity estimate's noise is large enough for the law's
    Coriolis term, quadratic in it, to add a sigma^2 drift)."""
    floors = [_noise_floor(s) for s in (0.0, 1e-5, 4e-5)]
    measured("error floor at sigma 0, 1e-5, 4e-5 (rad)", floors)
    measured("floor ratio for 4 x sigma", floors[2] / floors[1])
    assert floors[0] < 1e-3 * floors[1]
    assert floors[2] / floors[1] == pytest.approx(4.0, rel=0.2), floors


def test_the_delay_margin_agrees_with_the_sampled_prediction(measured):
    """Drake's discrete-time loop (AutoDiffXd Jacobian of its update) and the exact
    discretisation of the error system lose stability at the same delay. The joints'
    damping is set to zero in the arm and its model: Baxter's W2 damps itself faster
    than a 10 ms step (M/d = 0.86 ms), which a discrete plant cannot resolve."""
    h = 0.01
    game, sol = Nash().solve(24.0)
    m_star = sampled.largest_stable_delay(game.A, game.B[0], sum(sol.K), h)[0]
    assert m_star == 33
    undamped = ArmDeviation(damping_scale=0.0)
    radii = []
    for m in (m_star, m_star + 1):
        scenario = Scenario(hardware=Hardware(gravity_compensation="robot", control_rate_hz=1 / h, command_latency_s=m * h),
                            plant=undamped, controller_model=undamped, plant_config=discrete(h))
        loop = diagrams.build_closed_loop(scenario, trajectory=HOME, log=False)
        ctx, residual = ss.discrete_equilibrium(loop, loop.diagram.CreateDefaultContext(),
                                                models.ARM.home)
        assert residual < 1e-9
        radii.append(float(np.max(np.abs(np.linalg.eigvals(
            lin.discrete_update_jacobian(loop.diagram, ctx))))))
    assert radii[0] < 1.0 < radii[1], radii
    predicted = [sampled.delayed_spectral_radius(game.A, game.B[0], sum(sol.K), h, m)
                 for m in (m_star, m_star + 1)]
    measured(f"spectral radius at {m_star}, {m_star + 1} periods of 10 ms: Drake, exact "
             "discretisation", " ".join(f"{r:.6f}" for r in radii + list(predicted)))
    np.testing.assert_allclose(radii, predicted, atol=2e-4)


def test_coulomb_friction_leaves_the_predicted_steady_error(measured):
    """With friction f on S0 alone the law's restoring force M kp e1 can hold the arm
    anywhere it does not exceed f: the error band's edge is e1_S0 = (M^-1)_00 f / kp_S0.
    Approaching from outside, the arm comes to rest just inside that edge (its speed
    carries it a little further while the smoothed friction fades with it), then
    creeps only slowly (the smoothed Coulomb term is a steep viscous one below v_s)."""
    f, n = 0.1, 7
    hw = Hardware(gravity_compensation="robot", control_rate_hz=1000.0, coulomb_friction_nm=[f] + [0.0] * 6,
                  friction_smoothing_rad_s=1e-3)
    x0 = np.concatenate([models.ARM.home, np.zeros(n)])
    x0[0] -= 0.2                               # S0 starts 0.2 rad short of q_des
    run = hold(Scenario(duration=8.0, hardware=hw, plant_config=discrete(0.001)), x0=x0)
    plant = run.loop.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, models.ARM.home)
    M_inv = np.linalg.inv(plant.CalcMassMatrix(ctx))
    K = sum(run.loop.controller.setup.solution.K)
    kp = K[0, 0] + K[0, 7] * 1.0
    band = M_inv[0, 0] * f / kp
    measured("S0 error at rest, band edge (M^-1)_00 f / kp (rad)", [run.e1[-1, 0], band])
    assert 0.8 * band < run.e1[-1, 0] < band
    assert 0.03 < band < 0.2
    late = run.t >= 6.0
    assert np.max(np.abs(np.diff(run.e1[late, 0]) / np.diff(run.t[late]))) < 2e-3  # creeping


def test_an_unmodelled_payload_biases_the_error_as_the_stability_report_predicts(measured):
    payload = ArmDeviation(payload_kg=0.3)
    predicted = eq.equilibrium_loop(Scenario(plant=payload))[2][:7]
    nominal = Hardware(gravity_compensation="robot", control_rate_hz=1000.0, gravity_model="nominal")
    run = hold(Scenario(duration=30.0, plant=payload, hardware=nominal,
                        plant_config=discrete(0.001)))
    sag = run.q[-1] - models.ARM.home
    measured("0.3 kg payload: largest sag, largest distance from the predicted equilibrium (rad)",
             [np.max(np.abs(sag)), np.max(np.abs(run.q[-1] - predicted))])
    assert np.max(np.abs(sag)) > 0.1
    np.testing.assert_allclose(run.q[-1], predicted, atol=0.02 * np.max(np.abs(sag)))
    # The robot calibrated with the payload on compensates it: no sag.
    calibrated = dataclasses.replace(nominal, gravity_model="calibrated")
    run = hold(Scenario(duration=10.0, plant=payload, hardware=calibrated,
                        plant_config=discrete(0.001)))
    assert np.max(np.abs(run.q[-1] - models.ARM.home)) < 1e-3


def test_latency_compensation_cuts_the_tracking_error(measured):
    hw = Hardware(gravity_compensation="robot", control_rate_hz=1000.0, command_latency_s=0.004, sensor_rate_hz=1000.0)
    rms = []
    for compensate in (False, True):
        run = diagrams.simulate(Scenario(controller=Nash(latency_compensation=compensate),
                                         hardware=hw, plant_config=discrete(0.001)))
        rms.append(max(run.metrics["tracking_error_rms_after_settling_rad"].values()))
    measured("4 ms latency: RMS error without, with compensation (rad)", rms)
    assert rms[1] < 0.2 * rms[0], rms


@pytest.fixture(scope="module")
def twin_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("twin") / "run"
    assert cli.main(["run", "--config", "scenarios/baxter_twin.yaml", "--no-replay",
                     "--out", str(out)]) == 0
    return out


def test_the_twin_reproduces_the_papers_experimental_finding(twin_run, measured):
    m = json.loads((twin_run / "metrics.json").read_text())
    ideal = m["ideal"]
    data = np.load(twin_run / "timeseries.npz")
    e1 = data["q_des"] - data["q"]
    late = data["t"] >= 21.0
    for key in ("final_error_max_rad", "cost_relative_gap", "peak_torque_fraction_of_limit",
                "control_energy_players"):
        measured(f"{key}: twin, ideal", [m[key], ideal[key]])
    measured("after 21 s: largest std of e1 (rad)", np.max(np.std(e1[late], axis=0)))
    measured("real-time factor of the twin run", m["real_time_factor"])
    # The errors settle to a band that does not converge: still, and far from zero.
    assert m["final_error_max_rad"] > 1e3 * ideal["final_error_max_rad"]
    assert np.max(np.std(e1[late], axis=0)) < 0.2 * m["final_error_max_rad"]
    # The costs stop away from their optima, which the ideal run reaches.
    assert max(ideal["cost_relative_gap"]) < 1e-6
    assert min(m["cost_relative_gap"]) > 0.1
    # The torques exceed the ideal ones: the peak, and the players' corrections (the
    # total torque's energy need not, as the sagging arm holds less against gravity).
    assert m["peak_torque_fraction_of_limit"] > ideal["peak_torque_fraction_of_limit"]
    assert sum(m["control_energy_players"]) > 10 * sum(ideal["control_energy_players"])
    # What the controller saw and what the arm got are kept.
    for key in ("q_measured", "v_measured", "tau", "tau_applied"):
        assert key in data.files
    assert m["real_time_factor"] > 1.0
    assert (twin_run / "figures" / "costs_ideal.png").exists()


@pytest.mark.parametrize("field, value, match", [
    ("position_noise_rad", -1e-3, "hardware.position_noise_rad: -0.001 is invalid"),
    ("control_rate_hz", -1000.0, "hardware.control_rate_hz: -1000.0 is invalid"),
    ("encoder_ticks", -4, "hardware.encoder_ticks: -4 is invalid"),
    ("coulomb_friction_nm", [0.1] * 6 + [-0.1], r"hardware.coulomb_friction_nm\[6\]"),
    ("torque_bandwidth_hz", -5.0, "hardware.torque_bandwidth_hz: -5.0 is invalid"),
    ("sensor_latency_s", 0.001, "hardware.sensor_latency_s: .*needs? sampled sensors"),
    ("command_latency_s", 0.0025, "hardware.command_latency_s: .*needs a sampled controller"),
])
def test_bad_hardware_values_are_refused_naming_the_field(field, value, match):
    with pytest.raises(diagrams.ConfigError, match=match):
        Scenario(hardware=Hardware(**{field: value})).validate()


def test_latency_must_be_whole_periods_and_the_plant_step_the_control_period():
    with pytest.raises(diagrams.ConfigError, match=r"command_latency_s: .*whole number.*0.003"):
        Scenario(hardware=Hardware(gravity_compensation="robot", control_rate_hz=1000.0, command_latency_s=0.0025)).validate()
    with pytest.raises(diagrams.ConfigError, match="plant_config.time_step"):
        Scenario(hardware=Hardware(gravity_compensation="robot", control_rate_hz=500.0), plant_config=discrete(0.001)).validate()


def test_where_drake_cannot_linearise_the_twin_the_reason_is_given():
    two_rates = Scenario(hardware=Hardware(gravity_compensation="robot", control_rate_hz=1000.0, sensor_rate_hz=800.0),
                         plant_config=discrete(0.001))
    assert "two rates" in ss.why_not(two_rates)
    hybrid = Scenario(hardware=Hardware(gravity_compensation="robot", control_rate_hz=1000.0))
    assert "hybrid" in ss.why_not(hybrid)
    twin = diagrams.load_scenario("scenarios/baxter_twin.yaml")
    assert ss.why_not(twin) is None
    assert len(ss.smooth_part(twin)[1]) == 4     # encoders, noise, backlash, Coulomb friction


def test_the_robots_own_compensation_decides_whether_a_heavier_arm_sags(measured):
    """Issue 10's prototype finding: with the robot's gravity compensation calibrated on the
    true arm a 10 % heavier arm with 0.3 kg tracks within a band; from the nominal model
    the paper's soft gains let it sag by over a radian."""
    from baxter_nash.diagrams.studies import twin_effects as te
    cases = list(te.prototype_scenarios(diagrams.load_scenario("scenarios/baxter_twin.yaml"))
                 .items())
    calibrated, nominal = (te.prototype_row(label, s) for label, s in cases[-2:])
    assert "true arm" in calibrated["case"] and "nominal" in nominal["case"]
    for row in (calibrated, nominal):
        measured(f"{row['case']}: max, RMS 5-20 s, final (rad)",
                 [row["max_rad"], row["rms_rad"], row["final_rad"]])
    assert calibrated["rms_rad"] < 0.1 and calibrated["final_rad"] < 0.05
    assert nominal["rms_rad"] > 1.0 and nominal["final_rad"] > 1.0
