"""How well `identify` recovers the twin's levels: seeded twin logs of the excitation,
each identified, the estimates against the true levels and how often the 95 %
intervals cover them (README, Calibration)."""

from __future__ import annotations

import dataclasses

import numpy as np

from baxter_nash.diagrams.identification import excite
from baxter_nash.diagrams.identification.fit import identify
from baxter_nash.diagrams.scenario import apply_overrides

TRACKING = ("controller: !NashIntegral {game: {preset: paper}, cancel_damping: false, "
            "r_scale: [0.001], integral_weight: [300000.0]}")


def one_seed(scenario, seed, length_s):
    """(the identification report, the identified Hardware) of the twin's log of seed
    `seed`, the excitation tracked by the stiff NashIntegral."""
    cfg = dataclasses.replace(apply_overrides(scenario, [TRACKING]), seed=seed)
    traj, _ = excite.excitation_trajectory(length_s, seed)
    return identify(excite.logged_excitation(cfg, traj))


def summary(scenario, reports):
    """Per joint: the true Coulomb level, the estimates' median and worst error, and the
    intervals' coverage; the same for the gravity model error and the latency."""
    hw = scenario.hardware
    true_c = np.asarray(hw.coulomb_friction_nm or np.zeros(scenario.n_joints))
    est = np.array([r["coulomb_friction_nm"] for r in reports])
    lo = np.array([r["coulomb_friction_95"][0] for r in reports])
    hi = np.array([r["coulomb_friction_95"][1] for r in reports])
    err = np.abs(est - true_c)
    within = err <= np.maximum(0.10 * true_c, 0.01)
    g = np.array([r["gravity_model_error"] for r in reports])
    g_lo = np.array([r["gravity_model_error_95"][0] for r in reports])
    g_hi = np.array([r["gravity_model_error_95"][1] for r in reports])
    lat = np.array([r["command_latency_s"] for r in reports])
    return dict(
        seeds=len(reports), coulomb_true_nm=true_c.tolist(),
        coulomb_median_nm=np.median(est, axis=0).tolist(),
        coulomb_worst_error_nm=err.max(axis=0).tolist(),
        coulomb_within_10pct_or_0p01=within.sum(axis=0).tolist(),
        coulomb_covered=((lo <= true_c) & (true_c <= hi)).sum(axis=0).tolist(),
        gravity_model_error_true=hw.gravity_model_error,
        gravity_model_error_median=float(np.median(g)),
        gravity_model_error_covered=int(((g_lo <= hw.gravity_model_error)
                                         & (hw.gravity_model_error <= g_hi)).sum()),
        latency_true_s=hw.command_latency_s,
        latency_within_one_period=int(np.sum(np.abs(lat - hw.command_latency_s)
                                             <= hw.control_period + 1e-12)))


def reproduction(scenario, identified):
    """The scenario's twin run against the same run with its hardware section replaced by
    an identified one: (true, identified) worst-joint RMS error after settling and final
    error (run.metrics.table_row)."""
    from baxter_nash.diagrams.run.metrics import table_row
    from baxter_nash.diagrams.run.simulate import simulate
    rows = [table_row(simulate(s).metrics) for s in
            (scenario, dataclasses.replace(scenario, hardware=identified))]
    return [dict(rms_after_settling_rad=r["tracking_error_rms_after_settling_max_rad"],
                 final_error_rad=r["final_error_max_rad"]) for r in rows]
