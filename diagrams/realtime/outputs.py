"""What `robot` and `drive` write, and the true tracking of a drive joined from both
processes' logs by wall-clock time.

robot:  robot.json (its mode changes, the messages it lost, its loop timing),
        timeseries.npz (true and measured state, applied torque, mode), config.yaml.
drive:  drive.json (loop timing, message age, the watchdog and guards, the tracking as
        measured), timeseries.npz, config.yaml, figures/timing.png, figures/tracking.png.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from baxter_nash.systems.command_guard import GUARD, STALE, TORQUE

from baxter_nash.diagrams.run.outputs import write_files, writing
from baxter_nash.diagrams.scenario import dump_scenario
from baxter_nash.diagrams.realtime.timing import timing_stats

SETTLED_AFTER_S = 5.0
ROBOT_SCHEMA, DRIVE_SCHEMA = "baxter-nash/robot/1", "baxter-nash/drive/1"


def _log(logger, context):
    log = logger.FindLog(context)
    return log.sample_times(), log.data().T


def robot_timeseries(run):
    ctx = run.simulator.get_context()
    n = run.robot.x0.size // 2
    t, x = _log(run.robot.loggers["state"], ctx)
    _, measured = _log(run.robot.loggers["measured_state"], ctx)
    _, tau = _log(run.robot.loggers["tau_applied"], ctx)
    t_mode, mode = _log(run.robot.loggers["mode"], ctx)
    return dict(t=t, wall=run.clock.epoch_time(t), q=x[:, :n], v=x[:, n:],
                q_measured=measured[:, :n], v_measured=measured[:, n:], tau_applied=tau,
                t_mode=t_mode, mode=mode[:, 0])


def mode_changes(t_mode, mode):
    """[(time, mode name)] of each change in the robot's logged mode."""
    from baxter_nash.systems.torque_interface import MODE_NAMES
    change = np.nonzero(np.diff(mode) != 0)[0] + 1
    return [dict(time_s=float(t_mode[i]), mode=MODE_NAMES[float(mode[i])]) for i in change]


def _lost_while_serving(run):
    if run.robot.lost is None:
        return 0
    served = run.simulator.get_context().get_time()
    period = run.robot.scenario.hardware.sensor_period
    return int(run.robot.lost[:int(served / period) + 1].sum())


def robot_report(run, series):
    s = run.robot.scenario
    return dict(schema=ROBOT_SCHEMA,
                system="the twin as the robot (Baxter's torque-mode rules, wall-clock time)",
                lcm_url=s.robot_interface.lcm_url,
                served_s=float(run.simulator.get_context().get_time()),
                stopped_by=run.stopped_by,
                mode_changes=mode_changes(series["t_mode"], series["mode"]),
                holds=[e for e in run.events if e["mode"].startswith("holding")],
                lost_state_messages=_lost_while_serving(run),
                timing=timing_stats(run.clock, s.hardware.control_period))


def write_robot_outputs(run, out):
    series = robot_timeseries(run)
    return write_files(out, [
        ("robot.json", lambda p: p.write_text(json.dumps(robot_report(run, series), indent=2)
                                              + "\n")),
        ("timeseries.npz", lambda p: np.savez_compressed(p, **series)),
        ("config.yaml", lambda p: p.write_text(dump_scenario(run.robot.scenario)))])


def drive_timeseries(run):
    ctx = run.simulator.get_context()
    n = run.last_q.size
    t, x = _log(run.drive.loggers["state"], ctx)
    _, desired = _log(run.drive.loggers["desired"], ctx)
    _, tau = _log(run.drive.loggers["tau"], ctx)
    t_tick, sent = _log(run.drive.loggers["tau_sent"], ctx)
    _, mode = _log(run.drive.loggers["mode"], ctx)
    _, age = _log(run.drive.loggers["message_age"], ctx)
    _, stamp = _log(run.drive.loggers["stamp"], ctx)
    return dict(t=t, wall=run.clock.epoch_time(t), q_measured=x[:, :n], v_measured=x[:, n:],
                q_des=desired[:, :n], v_des=desired[:, n:2 * n], tau=tau, t_tick=t_tick,
                tau_sent=sent, mode=mode[:, 0], message_age=age[:, 0], stamp=stamp[:, 0])


def received_fraction(series, sensor_period):
    """The share of the robot's joint states the drive used: distinct stamps over the
    number the robot sent in the drive's span."""
    stamps = np.unique(series["stamp"])
    span = series["t_tick"][-1] - series["t_tick"][0]
    return float(stamps.size / max(1.0, span / sensor_period + 1))


def _tracking(t, error, start):
    """Final, largest and settled RMS of an error series (worst joint)."""
    after = t >= start + SETTLED_AFTER_S
    rms = np.sqrt(np.mean(error[after] ** 2, axis=0)) if after.any() else None
    return dict(final_error_max_rad=float(np.max(np.abs(error[-1]))),
                tracking_error_max_rad=float(np.max(np.abs(error))),
                tracking_error_rms_after_settling_max_rad=None if rms is None else float(
                    rms.max()))


def drive_report(run, series):
    d, s = run.drive, run.drive.scenario
    gctx = d.guard.GetMyContextFromRoot(run.simulator.get_context())
    trip = d.guard.trip(gctx)
    age = series["message_age"]
    modes = series["mode"]
    status = "guard_tripped" if trip else ("interrupted" if run.stopped_by else "ok")
    return dict(
        schema=DRIVE_SCHEMA, status=status, stopped_by=run.stopped_by,
        system="the controller in wall-clock time against the robot over LCM "
               f"({s.robot_interface.lcm_url}); tracking as measured by the robot's sensors",
        controller=type(s.controller).__name__, task_start_s=d.start,
        task_end_s=float(run.simulator.get_context().get_time()),
        timing=timing_stats(run.clock, s.hardware.control_period),
        message_age_ms=dict(p50=1e3 * float(np.percentile(age, 50)),
                            p99=1e3 * float(np.percentile(age, 99)),
                            max=1e3 * float(age.max())),
        ticks=dict(torque=int(np.sum(modes == TORQUE)), stale=int(np.sum(modes == STALE)),
                   guard=int(np.sum(modes == GUARD))),
        guard_trip=None if trip is None else dict(time_s=trip[0], reason=trip[1],
                                                  joint=trip[2]),
        state_messages_used=received_fraction(series, s.hardware.sensor_period),
        stale_episodes=_episodes(series["t_tick"], series["mode"] == STALE),
        measured=_tracking(series["t"], series["q_des"] - series["q_measured"], d.start))


def _episodes(t, flag):
    """[(start, end)] task times of each run of ticks where flag holds."""
    edges = np.diff(np.concatenate([[0], flag.astype(int), [0]]))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
    return [[float(t[a]), float(t[b])] for a, b in zip(starts, ends)]


def write_drive_outputs(run, out):
    from baxter_nash.diagrams.realtime.figures import drive_figures
    series = drive_timeseries(run)
    report = drive_report(run, series)
    paths = write_files(out, [
        ("drive.json", lambda p: p.write_text(json.dumps(report, indent=2) + "\n")),
        ("timeseries.npz", lambda p: np.savez_compressed(p, **series)),
        ("config.yaml", lambda p: p.write_text(dump_scenario(run.drive.scenario)))])
    paths += writing("figures", lambda: drive_figures(series, report, Path(out) / "figures"))
    return report, paths


def true_tracking(robot_dir, drive_dir):
    """The drive's tracking on the robot's true state: the drive's desired positions
    interpolated at the robot's samples by wall-clock time, over the drive's span."""
    robot = np.load(Path(robot_dir) / "timeseries.npz")
    drive = np.load(Path(drive_dir) / "timeseries.npz")
    wall_d = drive["wall"]
    inside = (robot["wall"] >= wall_d[0]) & (robot["wall"] <= wall_d[-1])
    wall, q = robot["wall"][inside], robot["q"][inside]
    q_des = np.column_stack([np.interp(wall, wall_d, drive["q_des"][:, k])
                             for k in range(q.shape[1])])
    task_t = drive["t"][0] + (wall - wall_d[0])
    return _tracking(task_t, q_des - q, drive["t"][0])
