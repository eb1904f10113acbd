"""A delay margin checked by simulation: the loop `run` simulates (the scenario's task,
then holding its last posture) with its command latency set to a given value; whether
the motion left once the task ends dies out or grows. (Holding a posture from rest
alone, Coulomb friction can keep a loop beyond its margin stuck.)"""

from __future__ import annotations

import dataclasses

import numpy as np

from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
from baxter_nash.diagrams.run.simulate import run_loop


def with_command_latency(scenario, latency_s):
    """The scenario with hardware.command_latency_s set to latency_s rounded to whole
    control periods."""
    hw = scenario.hardware
    m = int(round(latency_s / hw.control_period))
    return dataclasses.replace(scenario, hardware=dataclasses.replace(
        hw, command_latency_s=m * hw.control_period))


def motion_after_task(scenario, latency_s, hold_s, windows=4):
    """Run the loop (run.simulate.run_loop) with the given command latency through its
    task and hold_s beyond: (the largest joint speed in each of `windows` equal spans of
    the hold, the RunStatus). A run the monitor stops (joint limits, divergence) is a
    growing one."""
    duration = scenario.trajectory_duration + hold_s
    cfg = dataclasses.replace(with_command_latency(scenario, latency_s), duration=duration)
    loop = build_closed_loop(cfg)
    result = run_loop(loop)
    edges = np.linspace(loop.trajectory.end_time, duration, windows + 1)
    speeds = [float(np.max(np.abs(result.v[(result.t >= a) & (result.t <= b)]), initial=0.0))
              for a, b in zip(edges[:-1], edges[1:])]
    return speeds, result.status


def verdict(speeds, status):
    """"dies out" (the last span's largest speed under a quarter of the first's, the run
    not stopped by the monitor), else "does not die out" (it persists, as a limit cycle
    beside an unstable equilibrium, or grows)."""
    if status.ok and speeds[-1] < 0.25 * speeds[0]:
        return "dies out"
    return "does not die out"


def check_margin(scenario, margin_s, duration):
    """The loop simulated at 0.9 and 1.1 times a command-latency margin, through the task
    and `duration` s of holding: a list of dict(latency_s, speeds, verdict, status)."""
    rows = []
    for factor in (0.9, 1.1):
        latency = with_command_latency(scenario, factor * margin_s).hardware.command_latency_s
        speeds, status = motion_after_task(scenario, latency, duration)
        rows.append(dict(factor=factor, latency_s=latency, largest_speed_by_span=speeds,
                         verdict=verdict(speeds, status), status=status.status))
    return rows
