"""The hardware levels of a joint-state log (analysis.identification), as a report and as
the `hardware:` section that `run` reads.

Fitted: per joint Coulomb and viscous friction (beyond the URDF's damping), the robot
gravity model's error, the command latency and the actuators' torque bandwidth; read
off the log: the joint-state rate, the encoders' ticks and the position noise. Not
identifiable from these signals and so left out of the section (the report says so):
backlash, the velocity filter, the link perturbation.
"""

from __future__ import annotations

import numpy as np

from baxter_nash import models
from baxter_nash.analysis import identification as ident

from baxter_nash.diagrams.hardware import Hardware
from baxter_nash.diagrams.identification.excite import nominal_plant, rigid_terms

FRICTION_DECIMATION = 5          # the friction fit on every 5th sample (smoothed anyway)
FIT_WINDOW_S = 0.2               # one Savitzky-Golay window for the torque and the regressor
RIGID_WINDOW_S = 0.05            # the short window M(q) qdd + C v is evaluated from, before it
                                 # is smoothed by FIT_WINDOW_S like the torque
GUARD_S = FIT_WINDOW_S           # about slow samples and turns: a kept sample's window stays
                                 # half a window clear of them
EDGE_S = 0.5                     # the log's ends: the start's transient, the filter's edges
NOISE_WINDOW_S = 0.1             # the smoothing the position noise is measured about
SATURATION_FRACTION = 0.98


def _friction_gravity(log, plant, lim):
    """The friction fit on the log smoothed once, at its own rate, by one Savitzky-Golay
    window for every signal: the measured torque, the gravity model, and the rigid-body
    torque M(q) qdd + C(q, v) v evaluated at each sample from a short window's derivatives.
    Smoothing the torque is then matched term by term. (The rigid-body torque from the long
    window's own second derivative is smoothed differently from the torque it must match:
    that mismatch, growing as the window squared, had biased the gravity model's error by
    +5e-5 on an exactly modelled, noise-free twin.)"""
    smooth = ident.savgol_smoother(log.period_s, FIT_WINDOW_S)
    _, v_s, _ = ident.smoothed(log.t, log.q, window_s=FIT_WINDOW_S)
    rigid, _ = rigid_terms(plant, *ident.smoothed(log.t, log.q, window_s=RIGID_WINDOW_S),
                           gravity=False)
    pick = slice(None, None, FRICTION_DECIMATION)
    h = FRICTION_DECIMATION * log.period_s
    return ident.fit_friction_gravity(
        smooth(log.effort_measured)[pick], v_s[pick], smooth(rigid)[pick],
        smooth(log.gravity_model_effort)[pick], lim["damping"],
        guard_steps=int(round(GUARD_S / h)), edge_steps=int(round(EDGE_S / h)),
        lags=max(1, int(FIT_WINDOW_S / h)))


def identify(log):
    """(report dict, Hardware): every level of the module docstring with its 95 % interval."""
    plant, arm = nominal_plant()
    lim = models.arm_limits(plant, arm)
    fit = _friction_gravity(log, plant, lim)
    h = log.period_s
    demanded = log.effort_commanded + log.gravity_model_effort
    valid = np.all(np.abs(demanded) < SATURATION_FRACTION * lim["effort"], axis=1)
    lat = ident.fit_latency(log.effort_measured, log.effort_commanded, log.gravity_model_effort,
                            h, valid=valid)
    ticks = ident.encoder_ticks(log.q)
    noise = ident.position_noise(log.q, ident.smoothed(log.t, log.q, NOISE_WINDOW_S)[0], ticks)
    iv = fit.intervals()
    gravity_known = bool(np.any(log.gravity_model_effort))
    rate = round(1.0 / h, 6)
    hardware = Hardware(
        control_rate_hz=rate, command_latency_s=lat.periods / rate,
        gravity_compensation="robot" if gravity_known else "suppressed",
        gravity_model_error=float(fit.gravity_model_error) if gravity_known else 0.0,
        saturation=True,
        torque_bandwidth_hz=0.0 if not np.isfinite(lat.bandwidth_hz) else float(lat.bandwidth_hz),
        coulomb_friction_nm=[float(max(c, 0.0)) for c in fit.coulomb_nm],
        viscous_friction_nms=[float(max(c, 0.0)) for c in fit.viscous_nms],
        sensor_rate_hz=rate, encoder_ticks=ticks,
        position_noise_rad=float(noise))
    report = dict(
        schema="baxter-nash/identification/1",
        joints=list(log.joints), samples=int(log.t.size), period_s=h,
        coulomb_friction_nm=fit.coulomb_nm.tolist(),
        coulomb_friction_95=[iv["coulomb_nm"][0].tolist(), iv["coulomb_nm"][1].tolist()],
        viscous_friction_nms=fit.viscous_nms.tolist(),
        viscous_friction_95=[iv["viscous_nms"][0].tolist(), iv["viscous_nms"][1].tolist()],
        gravity_model_error=fit.gravity_model_error if gravity_known else None,
        gravity_model_error_95=list(iv["gravity_model_error"]) if gravity_known else None,
        inertia_scale=fit.inertia_scale.tolist(),
        command_latency_s=lat.latency_s, command_latency_periods=lat.periods,
        torque_bandwidth_hz=lat.bandwidth_hz if np.isfinite(lat.bandwidth_hz) else None,
        encoder_ticks=ticks, position_noise_rad=noise,
        regressor_condition_number=fit.condition_number,
        friction_fit_residual_rms_nm=fit.residual_rms_nm, friction_fit_samples=fit.samples,
        not_identified=["backlash_rad", "velocity_filter_hz", "plant.link_perturbation"],
        note="Coulomb and viscous friction beyond the URDF damping, per joint; the robot "
             "gravity model's relative error; latency from the commanded to the measured "
             "effort; intervals are 95 % (Newey-West)")
    return report, hardware


def format_identification(report, names):
    """The report as a table: per joint the Coulomb level with its 95 % interval and the
    viscous level, then the arm's levels."""
    lo, hi = report["coulomb_friction_95"]
    lines = [f"  {'joint':>6} {'Coulomb [N m] (95 %)':>28} {'viscous [N m s]':>16}"]
    for k, name in enumerate(names):
        lines.append(f"  {name:>6} {report['coulomb_friction_nm'][k]:>9.4f} "
                     f"[{lo[k]:.4f}, {hi[k]:.4f}] {report['viscous_friction_nms'][k]:>12.4f}")
    g = report["gravity_model_error"]
    lines.append(f"  gravity model error {'not identified' if g is None else f'{g:.4f}'}, "
                 f"command latency {1e3 * report['command_latency_s']:.1f} ms, torque bandwidth "
                 f"{report['torque_bandwidth_hz'] or 0:.1f} Hz, encoder ticks "
                 f"{report['encoder_ticks']}, position noise {report['position_noise_rad']:.2e} "
                 f"rad, regressor condition number {report['regressor_condition_number']:.2f}")
    return "\n".join(lines)


def hardware_yaml(hardware, source):
    """The identified section as a scenario file that `run --config` reads (merge it
    with a scenario by --set, or copy it in)."""
    from baxter_nash.diagrams.config.yaml_schema import dump_typed
    body = "".join(f"  {line}\n" for line in dump_typed(hardware).splitlines())
    return (f"# Identified by baxter-nash identify from {source}; not identified (kept at\n"
            "# their defaults): backlash_rad, velocity_filter_hz, plant.link_perturbation.\n"
            f"hardware:\n{body}")
