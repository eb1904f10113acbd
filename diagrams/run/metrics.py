"""The metrics.json dictionary of a run (schema baxter-nash/metrics/2, see README)."""

from __future__ import annotations

import functools
import importlib.metadata

import numpy as np

from baxter_nash import analysis as an
from baxter_nash.analysis.alpha_choice import SETTLE_TIME_S
from baxter_nash.diagrams.run.allocator import malloc_in_use


SCHEMA = "baxter-nash/metrics/2"


def versions():
    """The installed versions of the package and what it runs on (a new dict each call)."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def _versions():
    """Read once a process: reading the distributions' metadata took 9 % of a 2 s run."""
    def version(name):
        try:
            return importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return None
    return {**{name: version(name) for name in ("baxter-nash", "drake", "numpy", "scipy")},
            "malloc": malloc_in_use()}


def _integral(t, y):
    return float(np.trapezoid(y, t))


def applied_torque(result):
    """The torque that reached the arm (after the hardware slot, when there is one)."""
    s = result.series
    return s.get("tau_applied", s.get("tau_demanded", s["tau"]))


def saturated(result):
    """Per sample, whether any joint's demanded torque exceeded its effort limit."""
    s = result.series
    if "tau_applied" not in s or not result.scenario.hardware.saturation:
        return np.zeros(len(result.t), dtype=bool)
    demanded = s.get("tau_demanded", s["tau"])
    return np.any(np.abs(demanded) > result.loop.limits["effort"], axis=1)


def _per_joint(values, names):
    """{joint: value}, None where the value is undefined (a window the run never reached)."""
    return {k: (float(v) if np.isfinite(v) else None)
            for k, v in zip(names, np.asarray(values, dtype=float))}


def _tracking(result):
    e1 = result.e1
    names = result.scenario.arm_description.short_names
    window = (result.t >= SETTLE_TIME_S) & (result.t <= result.loop.trajectory.end_time)
    rms_task = np.sqrt(np.mean(e1[window] ** 2, axis=0)) if np.any(window) else \
        np.full(e1.shape[1], np.nan)
    return {
        "tracking_error_max_rad": _per_joint(np.max(np.abs(e1), axis=0), names),
        "tracking_error_rms_rad": _per_joint(np.sqrt(np.mean(e1 ** 2, axis=0)), names),
        "tracking_error_rms_after_settling_rad": _per_joint(rms_task, names),
        "final_error_rad": _per_joint(np.abs(e1[-1]), names),
        "final_error_max_rad": float(np.max(np.abs(e1[-1]))),
    }


def _torques(result):
    tau = applied_torque(result)
    names = result.scenario.arm_description.short_names
    effort = result.loop.limits["effort"]
    peak = np.max(np.abs(tau), axis=0)
    return {
        "peak_torque_nm": _per_joint(peak, names),
        "effort_limit_nm": _per_joint(effort, names),
        "peak_torque_fraction_of_limit": float(np.max(peak / effort)),
        "control_energy_torque_n2m2s": _integral(result.t, np.sum(tau ** 2, axis=1)),
        "time_saturated_s": _integral(result.t, saturated(result).astype(float)),
    }


def _game(result):
    setup = result.loop.controller.setup
    if setup is None or result.J is None:
        return {"control_energy_players": None, "cost_final": None,
                "cost_predicted_optimum": None, "cost_relative_gap": None}
    pred = setup.predicted_costs()
    final = result.J[-1].tolist()
    return {
        "control_energy_players": [_integral(result.t, np.sum(u ** 2, axis=1))
                                   for u in result.u],
        "cost_final": final,
        "cost_predicted_optimum": pred,
        "cost_relative_gap": [abs(a - b) / abs(b) if b else abs(a - b)
                              for a, b in zip(final, pred)],
    }


def _spectral_abscissa(result):
    """The design's closed-loop abscissa, and which model it belongs to."""
    d = result.loop.controller.design
    design = None if d is None else an.spectral_abscissa(d.A_cl)
    exact = result.scenario.exact_model and result.scenario.hardware.is_ideal
    return {"design": design,
            "design_model": "the controller's error system with its gains (nominal model)",
            "actual": design if exact else None,
            "actual_model": ("the same: the simulated arm is the controller's model" if exact
                             else "none computed: the simulated arm differs from the model; "
                                  "see `baxter-nash stability` for its linearisation")}


def compute_metrics(result):
    """metrics.json of a run (README); a run whose world says its task failed (the contact
    pick-and-place) gets that status, unless the monitor stopped it first."""
    world = result.scenario.world.metrics(result)
    failed = result.scenario.world.task_status(world, result) if result.status.ok else None
    if failed:
        result.status.__init__(failed[0], failed[1], None, failed[2])
    sim_time = float(result.t[-1]) if len(result.t) else 0.0
    wall = result.wall_time_s
    return {
        "schema": SCHEMA,
        "versions": versions(),
        "controller": type(result.scenario.controller).__name__,
        "status": result.status.as_dict(),
        "joints": list(result.scenario.arm_description.short_names),
        "config": result.scenario.as_dict(),
        **_tracking(result),
        **_torques(result),
        **_game(result),
        "closed_loop_spectral_abscissa": _spectral_abscissa(result),
        **world,
        "simulated_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
    }


def _worst(per_joint):
    """The largest of a {joint: value} table, and its joint (None, None when empty)."""
    values = {k: v for k, v in per_joint.items() if v is not None}
    if not values:
        return None, None
    joint = max(values, key=values.get)
    return values[joint], joint


def table_row(metrics):
    """A run's figures for one row of a table (compare, campaign, twin effects): each
    per-joint figure as its worst joint, the costs beside their optima, the status."""
    rms_settled, rms_joint = _worst(metrics["tracking_error_rms_after_settling_rad"])
    final, optimum = metrics["cost_final"], metrics["cost_predicted_optimum"]
    return dict(
        tracking_error_rms_after_settling_max_rad=rms_settled,
        tracking_error_rms_after_settling_joint=rms_joint,
        tracking_error_rms_max_rad=_worst(metrics["tracking_error_rms_rad"])[0],
        tracking_error_max_rad=_worst(metrics["tracking_error_max_rad"])[0],
        final_error_max_rad=metrics["final_error_max_rad"],
        peak_torque_max_nm=_worst(metrics["peak_torque_nm"])[0],
        peak_torque_fraction_of_limit=metrics["peak_torque_fraction_of_limit"],
        control_energy_torque_n2m2s=metrics["control_energy_torque_n2m2s"],
        time_saturated_s=metrics["time_saturated_s"],
        cost_final=final,
        cost_ratio=None if final is None else [a / b if b else None
                                               for a, b in zip(final, optimum)],
        status=metrics["status"]["status"],
        real_time_factor=metrics["real_time_factor"])
