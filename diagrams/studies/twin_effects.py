"""The twin's effects one by one and together, and its sensitivity to each assumed level.

Each row is the twin's scenario with one effect (or one assumed figure changed) on the
1 kHz discrete-plant loop, measured as RMS tracking error after settling, final error,
peak torque and J_i / J_i* (README, "The experimental twin").
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baxter_nash.diagrams.hardware.config import Hardware
from baxter_nash.diagrams.arm import ArmDeviation
from baxter_nash.diagrams.run.metrics import table_row
from baxter_nash.diagrams.run.simulate import ideal_of, simulate


def _alone(twin, **fields):
    hw = Hardware(control_rate_hz=twin.hardware.control_rate_hz, gravity_compensation="robot")
    plant = fields.pop("plant", ArmDeviation())
    return dataclasses.replace(twin, hardware=dataclasses.replace(hw, **fields), plant=plant)


def effect_scenarios(twin):
    """{label: scenario}: the ideal arm, the 1 kHz loop, each effect alone, all together."""
    hw = twin.hardware
    sensors = dict(sensor_rate_hz=hw.sensor_rate_hz or 1000.0)
    return {
        "ideal arm (continuous, exact)": ideal_of(twin),
        "1 kHz loop, discrete plant": _alone(twin),
        f"command latency {1e3 * hw.command_latency_s:g} ms": _alone(
            twin, command_latency_s=hw.command_latency_s),
        "joint states sampled (1 ms read)": _alone(twin, **sensors),
        f"velocity filter {hw.velocity_filter_hz:g} Hz": _alone(
            twin, velocity_filter_hz=hw.velocity_filter_hz, **sensors),
        f"encoders {hw.encoder_ticks} ticks/rev": _alone(
            twin, encoder_ticks=hw.encoder_ticks, **sensors),
        f"position noise {hw.position_noise_rad:g} rad": _alone(
            twin, position_noise_rad=hw.position_noise_rad, **sensors),
        f"backlash {max(hw.backlash_rad or [0]):g} rad": _alone(
            twin, backlash_rad=hw.backlash_rad, **sensors),
        f"SEA torque lag {hw.torque_bandwidth_hz:g} Hz": _alone(
            twin, torque_bandwidth_hz=hw.torque_bandwidth_hz),
        "Coulomb friction (twin levels)": _alone(
            twin, coulomb_friction_nm=hw.coulomb_friction_nm,
            friction_smoothing_rad_s=hw.friction_smoothing_rad_s),
        f"gravity model error {100 * hw.gravity_model_error:g} %": _alone(
            twin, gravity_model_error=hw.gravity_model_error),
        "effort limits (saturation)": _alone(twin, saturation=True),
        f"links perturbed {100 * twin.plant.link_perturbation:g} %": _alone(
            twin, plant=twin.plant),
        "all together (baxter_twin.yaml)": twin,
    }


def _scaled(values, factor):
    return [factor * v for v in values]


def sensitivity_scenarios(twin):
    """{label: scenario}: the whole twin with one assumed level changed."""
    hw = twin.hardware

    def with_hw(**fields):
        return dataclasses.replace(twin, hardware=dataclasses.replace(hw, **fields))
    out = {}
    for err in (0.0, 0.005, 0.05):
        out[f"gravity model error {100 * err:g} %"] = with_hw(gravity_model_error=err)
    for factor in (0.0, 0.1, 3.0):
        # Steeper friction needs a wider smoothing to step stably (twin.check_friction_step).
        out[f"Coulomb friction x{factor:g}"] = with_hw(
            coulomb_friction_nm=_scaled(hw.coulomb_friction_nm, factor),
            friction_smoothing_rad_s=hw.friction_smoothing_rad_s * max(1.0, factor))
    for bw in (5.0, 100.0):
        out[f"SEA torque lag {bw:g} Hz"] = with_hw(torque_bandwidth_hz=bw)
    for factor in (0.0, 3.0):
        out[f"backlash x{factor:g}"] = with_hw(backlash_rad=_scaled(hw.backlash_rad, factor))
    for sigma in (0.0, 1e-3):
        out[f"position noise {sigma:g} rad"] = with_hw(position_noise_rad=sigma)
    for ticks in (4096, 2**18):
        out[f"encoders {ticks} ticks/rev"] = with_hw(encoder_ticks=ticks)
    for level in (0.0, 0.15):
        out[f"links perturbed {100 * level:g} %"] = dataclasses.replace(
            twin, plant=dataclasses.replace(twin.plant, link_perturbation=level))
    return out


def prototype_scenarios(twin):
    """{label: scenario}: issue 10's prototype cases, the paper's gains at 1 kHz with the
    robot adding gravity compensation (from the true arm, or from the nominal model), and
    only the latency of the twin's other effects."""
    from baxter_nash.diagrams.controllers import Nash

    def case(latency, plant=ArmDeviation(), gravity_model="calibrated"):
        hw = Hardware(control_rate_hz=twin.hardware.control_rate_hz, command_latency_s=latency,
                      gravity_compensation="robot", gravity_model=gravity_model)
        return dataclasses.replace(twin, controller=Nash(preset="paper"), hardware=hw,
                                   plant=plant, controller_model=ArmDeviation())
    heavy = ArmDeviation(mass_scale=1.1, payload_kg=0.3)
    lag = twin.hardware.command_latency_s
    return {"exact model, 1 kHz hold, no delay": case(0.0),
            f"exact model, {1e3 * lag:g} ms delay": case(lag),
            f"mass x1.05, compensation from the true arm, {1e3 * lag:g} ms":
                case(lag, ArmDeviation(mass_scale=1.05)),
            f"mass x1.1 + 0.3 kg, compensation from the true arm, {1e3 * lag:g} ms":
                case(lag, heavy),
            f"mass x1.1 + 0.3 kg, compensation from the nominal model, {1e3 * lag:g} ms":
                case(lag, heavy, "nominal")}


def prototype_row(label, scenario, window=(5.0, 20.0)):
    """The prototype's figures: max error, RMS over `window`, final error (worst joint)."""
    run = simulate(scenario)
    e = np.abs(run.e1)
    inside = (run.t >= window[0]) & (run.t <= window[1])
    return dict(case=label, max_rad=float(e.max()),
                rms_rad=float(np.sqrt(np.mean(run.e1[inside] ** 2, axis=0)).max()),
                final_rad=float(e[-1].max()), status=run.status.status)


def prototype_markdown(rows):
    lines = ["| case | max / RMS 5-20 s / final (rad, worst joint) |", "|---|---|"]
    lines += [f"| {r['case']} | {r['max_rad']:.2g} / {r['rms_rad']:.2g} / {r['final_rad']:.2g} |"
              for r in rows]
    return "\n".join(lines)


def measure(scenario):
    """The table's figures of one run."""
    r = table_row(simulate(scenario).metrics)
    rms = r["tracking_error_rms_after_settling_max_rad"]
    return dict(rms_max_rad=float("nan") if rms is None else rms,
                rms_joint=r["tracking_error_rms_after_settling_joint"] or "-",
                final_max_rad=r["final_error_max_rad"],
                peak_torque_fraction=r["peak_torque_fraction_of_limit"],
                cost_ratio=r["cost_ratio"], status=r["status"],
                real_time_factor=r["real_time_factor"])


def table(scenarios, progress=None):
    rows = []
    for label, scenario in scenarios.items():
        rows.append(dict(case=label, **measure(scenario)))
        if progress:
            progress(rows[-1])
    return rows


def markdown(rows):
    lines = ["| case | RMS error after 5 s (worst joint) | final error | peak torque / limit | "
             "J_1/J_1*, J_2/J_2* |", "|---|---|---|---|---|"]
    for r in rows:
        ratio = ", ".join(f"{x:.3g}" for x in r["cost_ratio"]) if r["cost_ratio"] else "-"
        lines.append(f"| {r['case']} | {r['rms_max_rad']:.2e} rad ({r['rms_joint']}) | "
                     f"{r['final_max_rad']:.2e} rad | {100 * r['peak_torque_fraction']:.0f} % | "
                     f"{ratio} |")
    return "\n".join(lines)


def summary(rows):
    """Median real-time factor of the rows (the twin's speed)."""
    return float(np.median([r["real_time_factor"] for r in rows]))
