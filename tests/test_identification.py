"""Identification (issue 21): the least-squares fit against data of known levels, the
latency search against a known delay and lag, the twin's own log recovered, the CSV
layout, and the encoders as a sensor (tests/test_twin.py)."""

import numpy as np
import pytest

from baxter_nash import models
from baxter_nash.analysis import identification as ident
from baxter_nash.diagrams import cli
from baxter_nash.diagrams.identification import excite
from baxter_nash.diagrams.identification.fit import identify
from baxter_nash.diagrams.identification.log import read_log, write_log
from baxter_nash.diagrams.scenario import load_scenario_text


def test_the_fit_recovers_known_levels_and_its_intervals_cover_them():
    """y = beta r + gamma g + Fc sign(v) + fv v + d v + AR(1) noise, 200 draws: the 95 %
    Newey-West intervals cover Fc in about 95 % of them."""
    rng = np.random.default_rng(0)
    T, n = 4000, 3
    t = np.arange(T) * 0.01
    Fc, fv, beta, gamma = np.array([0.2, 0.05, 1.0]), np.array([0.1, 0.0, 0.3]), \
        np.array([1.05, 0.95, 1.0]), 0.98
    covered, errors = 0, []
    for draw in range(200):
        phase = rng.uniform(0, 2 * np.pi, n)
        v = np.sin(0.7 * t[:, None] * (1 + np.arange(n)) + phase)
        r, g = np.cos(1.3 * t[:, None] + phase) * 3.0, 5.0 + np.sin(0.2 * t[:, None] + phase)
        e = np.zeros((T, n))
        w = rng.normal(0.0, 0.05, (T, n))
        for k in range(1, T):
            e[k] = 0.8 * e[k - 1] + w[k]
        y = beta * r + gamma * g + Fc * np.sign(v) + fv * v + 0.7 * v + e
        fit = ident.fit_friction_gravity(y, v, r, g, np.full(n, 0.7), lags=20)
        lo, hi = fit.intervals()["coulomb_nm"]
        covered += int(lo[0] <= Fc[0] <= hi[0])
        errors.append(fit.coulomb_nm - Fc)
    assert np.max(np.abs(np.mean(errors, axis=0))) < 0.002           # unbiased
    assert 0.90 <= covered / 200 <= 0.99


def test_the_samples_about_a_change_of_direction_are_left_out_for_every_joint():
    """Joint 1 turns at sample 500 and joint 0 only slows (without turning) at 300: joint
    0's own slow stretch is left out of its equation alone; joint 1's turn, of both."""
    T = 1000
    k = np.arange(T)
    v = np.column_stack([0.5 - 0.48 * np.exp(-((k - 300) / 20.0) ** 2), 0.01 * (500 - k)])
    used = ident.fitted_samples(v, min_speed=0.05, guard_steps=10, edge_steps=50)
    assert not used[:50].any() and not used[-50:].any()
    turn = np.flatnonzero(np.abs(v[:, 1]) <= 0.05)               # samples 495..505
    near_turn = np.arange(turn[0] - 10, turn[-1] + 11)
    assert not used[near_turn].any()                            # both joints
    assert used[near_turn[0] - 1].all() and used[near_turn[-1] + 1].all()
    assert used[300, 1] and not used[300, 0]                    # joint 0's slow stretch: its own
    assert np.abs(v[300, 0]) <= 0.05


def test_the_latency_search_finds_a_known_delay_and_lag():
    rng = np.random.default_rng(1)
    h, T, L, a = 0.001, 6000, 4, np.exp(-2 * np.pi * 20.0 * 0.001)
    u = np.cumsum(rng.normal(0, 0.3, (T, 2)), axis=0) * 0.01 + rng.normal(0, 0.5, (T, 2))
    g = np.full((T, 2), 3.0)
    y = np.zeros((T, 2))
    for k in range(1, T):
        w = (u[k - L] if k >= L else 0.0) + g[k]
        y[k] = a * y[k - 1] + (1 - a) * w
    fit = ident.fit_latency(y, u, g, h)
    assert fit.periods == L
    assert fit.bandwidth_hz == pytest.approx(20.0, rel=1e-6)


TWIN = """
controller: !NashIntegral {game: {preset: paper}, cancel_damping: false, r_scale: [0.001],
                           integral_weight: [300000.0]}
hardware:
  control_rate_hz: 1000.0
  command_latency_s: 0.004
  gravity_compensation: robot
  gravity_model_error: 0.02
  saturation: true
  torque_bandwidth_hz: 20.0
  coulomb_friction_nm: [0.17, 0.203, 0.437, 0.1, 0.210, 0.159, 0.005]
  backlash_rad: [0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017]
  sensor_rate_hz: 1000.0
  encoder_ticks: 16384
  position_noise_rad: 0.0002
  velocity_filter_hz: 40.0
plant_config: {time_step: 0.001}
"""


@pytest.fixture(scope="module")
def twin_log(tmp_path_factory):
    cfg = load_scenario_text(TWIN)
    traj, report = excite.excitation_trajectory(20.0, seed=3)
    path = tmp_path_factory.mktemp("log") / "log.csv"
    write_log(excite.logged_excitation(cfg, traj), path)
    return cfg, report, path


def test_identify_recovers_the_twins_levels_from_its_log(twin_log, measured):
    """A 20 s excitation of an exactly modelled twin with noise, encoders and the joints'
    play: every joint's Coulomb level within 10 % (or 0.01 N m), the gravity model error,
    the latency, the torque lag, the encoders' ticks and the noise."""
    cfg, report, path = twin_log
    assert report["regressor_condition_number"] < 10 and report["peak_torque_fraction"] <= 0.8
    r, hw = identify(read_log(path, models.ARM.joint_names))
    true = np.array(cfg.hardware.coulomb_friction_nm)
    found = np.array(r["coulomb_friction_nm"])
    measured("Coulomb identified / true", found / true)
    tolerance = np.maximum(0.10 * true, 0.01)
    assert np.all(np.abs(found - true) <= tolerance)
    assert r["gravity_model_error"] == pytest.approx(0.02, abs=0.002)
    assert r["command_latency_periods"] == 4
    assert r["torque_bandwidth_hz"] == pytest.approx(20.0, rel=0.05)
    assert r["encoder_ticks"] == 16384
    assert r["position_noise_rad"] == pytest.approx(2e-4, rel=0.2)
    hw.validate("hardware", 7)


CLEAN = TWIN.replace("torque_bandwidth_hz: 20.0", "torque_bandwidth_hz: 0.0").replace(
    "encoder_ticks: 16384", "encoder_ticks: 0").replace(
    "position_noise_rad: 0.0002", "position_noise_rad: 0.0").replace(
    "backlash_rad: [0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017]", "backlash_rad: []")


@pytest.fixture(scope="module")
def clean_log():
    """A twin without noise, encoders, play or lag, exactly modelled: its log carries
    the arm's own dynamics and nothing else."""
    cfg = load_scenario_text(CLEAN)
    assert not cfg.plant.link_perturbation and not cfg.hardware.position_noise_rad
    traj, _ = excite.excitation_trajectory(20.0, seed=3)
    return cfg, excite.logged_excitation(cfg, traj)


def test_each_row_is_stamped_with_the_time_its_position_was_read(clean_log):
    """The robot's gravity model is the arm's with every mass 2 % heavier, so in every row
    it is 1.02 times the nominal model's gravity at that row's position, to rounding. (Rows
    stamped at the sample's publication instead hold the position one period older: the
    ratio then ranged 1.010 to 1.030.)"""
    cfg, log = clean_log
    plant, _ = excite.nominal_plant()
    _, g = excite.rigid_terms(plant, log.q, np.zeros_like(log.q), np.zeros_like(log.q))
    loaded = np.abs(g) > 1.0
    ratio = log.gravity_model_effort[loaded] / g[loaded]
    np.testing.assert_allclose(ratio, 1.0 + cfg.hardware.gravity_model_error, rtol=1e-9)


def test_the_fit_of_a_noise_free_log_has_no_smoothing_bias(clean_log, measured):
    """The gravity model's error of an exactly modelled, noise-free twin to 1e-5 (the
    rigid-body torque taken from the long window's own second derivative had left it
    +5e-5 high, a bias growing as the window squared), and every Coulomb level to 2 % or
    1 mN m."""
    cfg, log = clean_log
    r, _ = identify(log)
    measured("gravity model error, noise-free twin", r["gravity_model_error"])
    assert r["gravity_model_error"] == pytest.approx(cfg.hardware.gravity_model_error, abs=1e-5)
    true = np.array(cfg.hardware.coulomb_friction_nm)
    found = np.array(r["coulomb_friction_nm"])
    measured("Coulomb identified - true, noise-free twin [N m]", found - true)
    assert np.all(np.abs(found - true) <= np.maximum(0.02 * true, 0.001))


def test_the_log_layout_is_checked(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,q_left_s0\n0,1\n")
    code = cli.main(["identify", str(bad), "--out", str(tmp_path / "o")])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == cli.EXIT_USAGE and len(err) == 1
    assert err[0].startswith("baxter-nash identify: error: LOG: ") and "no column" in err[0]
    assert not (tmp_path / "o").exists()


def test_the_friction_level_scales_as_one_field():
    from baxter_nash.diagrams.config.yaml_schema import ConfigError
    from baxter_nash.diagrams.hardware import Hardware
    hw = Hardware(coulomb_friction_nm=[0.1] * 7, viscous_friction_nms=[0.2] * 7,
                  friction_scale=2.5)
    assert hw.coulomb == [0.25] * 7 and hw.viscous == [0.5] * 7 and not hw.is_ideal
    assert Hardware(coulomb_friction_nm=[0.1] * 7, friction_scale=0.0).is_ideal
    with pytest.raises(ConfigError, match=r"hardware.friction_scale: -1.0 is invalid"):
        Hardware(friction_scale=-1.0).validate("hardware", 7)
