"""An excitation trajectory for identification, and the twin logging it.

Seeded random waypoints about the home posture, joined by the project's rest-to-rest
quintics at half of each joint's speed limit, every joint within its limits (with a
margin) and the nominal inverse dynamics within a fraction of the effort limits; its
figure of merit is the condition number of the identification regressor along the
planned motion (analysis.identification.regressor).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baxter_nash import models
from baxter_nash.analysis import identification as ident
from baxter_nash.systems import SmoothJointTrajectory

from baxter_nash.diagrams.arm import ArmDeviation, arm_plant
from baxter_nash.diagrams.identification.log import JointLog
from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
from baxter_nash.diagrams.run.simulate import run_loop
from baxter_nash.diagrams.world import Welded

LIMIT_MARGIN_RAD = 0.15
TORQUE_FRACTION = 0.8
SPEED_FRACTION = 0.5


def nominal_plant():
    """The arm's nominal model (the URDF's figures), as the identification uses it."""
    return arm_plant(ArmDeviation())


def rigid_terms(plant, q, v, a, gravity=True):
    """(M(q) a + C(q, v) v, g(q)) of the plant along samples (T, n) each; g is None
    when `gravity` is false (it costs about what the rest does)."""
    ctx = plant.CreateDefaultContext()
    rigid = np.empty_like(q)
    g = np.empty_like(q) if gravity else None
    for k in range(q.shape[0]):
        plant.SetPositions(ctx, q[k])
        plant.SetVelocities(ctx, v[k])
        rigid[k] = plant.CalcMassMatrix(ctx) @ a[k] + plant.CalcBiasTerm(ctx)
        if gravity:
            g[k] = -plant.CalcGravityGeneralizedForces(ctx)
    return rigid, g


def excitation_trajectory(duration_s=60.0, seed=0, amplitude_rad=0.6, samples_dt=0.02):
    """(trajectory, report): seeded waypoints within amplitude_rad of home and the joint
    limits (less LIMIT_MARGIN_RAD), segments timed at half the speed limits, each drawn
    again (with the amplitude shrunk) until the nominal torque stays within
    TORQUE_FRACTION of the effort limits. report: the waypoints' count, the peak speed
    and torque fractions and the regressor's condition number along the plan."""
    plant, arm = nominal_plant()
    lim = models.arm_limits(plant, arm)
    rng = np.random.default_rng(seed)
    home = models.ARM.home
    lo = np.maximum(lim["lower"] + LIMIT_MARGIN_RAD, home - amplitude_rad)
    hi = np.minimum(lim["upper"] - LIMIT_MARGIN_RAD, home + amplitude_rad)
    for shrink in (1.0, 0.8, 0.6, 0.4):
        draws = rng.uniform(lo, hi, size=(int(duration_s), home.size)).T
        for count in range(max(2, int(duration_s)), 1, -1):     # fill duration_s, no more
            W = home[:, None] + shrink * (draws[:, :count] - home[:, None])
            W = np.column_stack([home, W, home])
            traj = SmoothJointTrajectory.through(W, lim["velocity"], duration_s,
                                                 speed_fraction=SPEED_FRACTION, min_segment=0.8)
            if traj.end_time <= duration_s * (1.0 + 1e-9):
                break
        t = np.arange(0.0, traj.end_time, samples_dt)
        q, v, a = traj.sample(t)
        rigid, gravity = rigid_terms(plant, q, v, a)
        torque = np.max(np.abs(rigid + gravity) / lim["effort"])
        if torque <= TORQUE_FRACTION:
            break
    else:
        raise ValueError(f"no excitation within {TORQUE_FRACTION:.0%} of the effort limits")
    moving = np.abs(v) > 0.05
    X, _, _ = ident.regressor(v, rigid, gravity, moving)
    scale = np.sqrt(np.sum(X**2, axis=0))
    return traj, dict(waypoints=int(W.shape[1]), duration_s=float(traj.end_time),
                      peak_speed_fraction=float(np.max(np.abs(v) / lim["velocity"])),
                      peak_torque_fraction=float(torque), amplitude_scale=shrink,
                      regressor_condition_number=float(np.linalg.cond(X / scale)))


def logged_excitation(scenario, trajectory):
    """The scenario's arm, hardware and controller following the excitation (the welded
    world), logged at the joint-state rate as a JointLog: what the robot would publish.
    Each row is stamped, as Baxter stamps /robot/joint_states, with the time its position
    was read: the measured state a sample shows was read `latency_samples()[0]` earlier
    (the sensor's hold and latency), so its efforts are the ones of that instant."""
    hw = scenario.hardware
    period = hw.sensor_period or hw.control_period or 0.001
    cfg = dataclasses.replace(scenario, world=Welded(), duration=trajectory.end_time + 0.5,
                              log_period=period)
    result = run_loop(build_closed_loop(cfg, trajectory=trajectory))
    if not result.status.ok:
        raise ValueError(f"the excitation run ended {result.status.status} at "
                         f"{result.status.time_s:.3f} s: {result.status.detail}")
    s, n = result.series, result.q.shape[1]
    measured = s.get("measured_state")
    q, v = (result.q, result.v) if measured is None else (measured[:, :n], measured[:, n:])
    held, demanded = s.get("tau_held", s["tau"]), s.get("tau_demanded", s.get("tau_held", s["tau"]))
    age = 0 if measured is None else int(round(hw.latency_samples()[0] / period))
    read, at = slice(age, None), slice(None, result.t.size - age)
    return JointLog(t=result.t[at], q=q[read], v=v[read], effort_commanded=s["tau"][at],
                    effort_measured=s.get("tau_applied", demanded)[at],
                    gravity_model_effort=(demanded - held)[at], joints=models.ARM.joint_names)


def write_trajectory(trajectory, path, period_s=0.01):
    """The excitation as a CSV a robot's own position controller can play: time_s,
    q_<joint>..., v_<joint>... every period_s."""
    t = np.arange(0.0, trajectory.end_time + 0.5 * period_s, period_s)
    q, v, _ = trajectory.sample(t)
    names = models.ARM.joint_names
    header = ",".join(["time_s"] + [f"q_{j}" for j in names] + [f"v_{j}" for j in names])
    np.savetxt(path, np.column_stack([t, q, v]), delimiter=",", header=header, comments="",
               fmt="%.9g")
    return path
