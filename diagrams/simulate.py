"""Run the closed loop and summarise it: time series and metrics.json (schema in README)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

import analysis as an
import models

from .config import ScenarioConfig
from .pick_and_place import build_pick_and_place


@dataclass
class SimulationResult:
    config: ScenarioConfig
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_des: np.ndarray
    e: np.ndarray
    tau: np.ndarray
    u: list
    J: np.ndarray
    saturated: np.ndarray
    metrics: dict
    handles: object = field(repr=False, default=None)

    def timeseries(self):
        d = dict(t=self.t, q=self.q, v=self.v, q_des=self.q_des, e=self.e, tau=self.tau,
                 J=self.J, saturated=self.saturated)
        for i, u in enumerate(self.u):
            d[f"u{i + 1}"] = u
        return d


FIXED_STEP = ("runge_kutta2", "semi_explicit_euler")


def make_simulator(diagram, config, x0, plant):
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(ctx), x0)
    integrator = ResetIntegratorFromFlags(sim, config.integrator, config.max_step)
    if config.integrator not in FIXED_STEP:
        integrator.set_target_accuracy(config.accuracy)
    sim.Initialize()
    return sim


def _predicted_values(handles):
    e0 = handles.e0
    sol = handles.solution
    P = sol.P if isinstance(sol, an.NashSolution) else sol.P(0.0)
    return [0.5 * float(e0 @ p @ e0) for p in P]


def compute_metrics(result, wall, sim_time):
    """The metrics.json dictionary of a run (schema baxter-nash/metrics/1, see README)."""
    h = result.handles
    t, tau, J, sat = result.t, result.tau, result.J, result.saturated
    e1 = result.e[:, :h.plant.num_velocities()]
    lim = models.arm_limits(h.plant, h.arm)
    dt = np.diff(t)
    trap = lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * dt))
    sol = h.solution
    pred = _predicted_values(h)
    names = list(models.SHORT_NAMES)
    per_joint = lambda v: dict(zip(names, np.asarray(v).tolist()))
    peak_tau = np.max(np.abs(tau), axis=0)
    return {
        "schema": "baxter-nash/metrics/1",
        "joints": names,
        "config": h.config.as_dict(),
        "tracking_error_max_rad": per_joint(np.max(np.abs(e1), axis=0)),
        "tracking_error_rms_rad": per_joint(np.sqrt(np.mean(e1**2, axis=0))),
        "final_error_rad": per_joint(np.abs(e1[-1])),
        "final_error_max_rad": float(np.max(np.abs(e1[-1]))),
        "peak_torque_nm": per_joint(peak_tau),
        "effort_limit_nm": per_joint(lim["effort"]),
        "peak_torque_fraction_of_limit": float(np.max(peak_tau / lim["effort"])),
        "control_energy_torque_n2m2s": trap(np.sum(tau**2, axis=1)),
        "control_energy_players": [trap(np.sum(ui**2, axis=1)) for ui in result.u],
        "cost_final": J[-1].tolist(),
        "cost_predicted_optimum": pred,
        "cost_relative_gap": [abs(a - b) / abs(b) if b else abs(a - b)
                              for a, b in zip(J[-1].tolist(), pred)],
        "closed_loop_spectral_abscissa": (an.spectral_abscissa(sol.A_cl)
                                          if isinstance(sol, an.NashSolution) else None),
        "time_saturated_s": trap(sat[:, 0]),
        "simulated_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
    }


def simulate(config: ScenarioConfig, meshcat=None, progress=None):
    """Build and run the scenario; returns a SimulationResult with metrics.

    progress: optional callable(t, duration) called about every simulated second.
    """
    config.validate()
    diagram, h = build_pick_and_place(config, meshcat=meshcat)
    sim = make_simulator(diagram, config, h.x0, h.plant)
    if meshcat is not None:
        from .replay import start_recording
        start_recording(h)
    wall0 = time.perf_counter()
    if progress is None:
        sim.AdvanceTo(config.duration)
    else:
        for t in np.append(np.arange(1.0, config.duration, 1.0), config.duration):
            sim.AdvanceTo(float(t))
            progress(float(t), config.duration)
    wall = time.perf_counter() - wall0
    ctx = sim.get_context()
    logs = {k: lg.FindLog(ctx) for k, lg in h.loggers.items()}
    data = {k: log.data().T for k, log in logs.items()}
    n = h.plant.num_velocities()
    result = SimulationResult(
        config=config, t=logs["state"].sample_times(), q=data["state"][:, :n],
        v=data["state"][:, n:], q_des=data["q_des"], e=data["e"], tau=data["tau"],
        u=[data[f"u{i}"] for i in range(h.game.N)], J=data["J"], saturated=data["saturated"],
        metrics=None, handles=h)
    result.metrics = compute_metrics(result, wall, float(ctx.get_time()))
    return result


def write_outputs(result: SimulationResult, out_dir):
    """metrics.json and timeseries.npz into out_dir (which must exist)."""
    from pathlib import Path
    out = Path(out_dir)
    (out / "metrics.json").write_text(json.dumps(result.metrics, indent=2) + "\n")
    np.savez_compressed(out / "timeseries.npz", **result.timeseries())
    return [out / "metrics.json", out / "timeseries.npz"]
