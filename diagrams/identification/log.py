"""A joint-state log, as Baxter publishes it, in one CSV layout (README, "Calibration").

Columns, one row per sample at the joint-state rate, joints in the arm's order:

    time_s, q_<joint>..., v_<joint>..., effort_commanded_<joint>...,
    effort_measured_<joint>..., gravity_model_effort_<joint>...

q, v: /robot/joint_states position and velocity (what the robot measures); effort
commanded: the torque the controller sent (JointCommand, TORQUE_MODE); effort measured:
/robot/joint_states effort (the series-elastic springs' torque); gravity model effort:
/robot/limb/left/gravity_compensation_torques gravity_model_effort (what the robot adds).
Joint names are the arm's URDF names (left_s0, ..., left_w2).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np

from baxter_nash.diagrams.config.yaml_schema import ConfigError, read_text

GROUPS = ("q", "v", "effort_commanded", "effort_measured", "gravity_model_effort")


@dataclass
class JointLog:
    t: np.ndarray                       # (T,) s
    q: np.ndarray                       # (T, n) rad
    v: np.ndarray                       # (T, n) rad/s
    effort_commanded: np.ndarray        # (T, n) N m
    effort_measured: np.ndarray         # (T, n) N m
    gravity_model_effort: np.ndarray    # (T, n) N m
    joints: tuple

    @property
    def period_s(self):
        return float(np.median(np.diff(self.t)))


def columns(joints):
    return ["time_s"] + [f"{g}_{j}" for g in GROUPS for j in joints]


def write_log(log, path):
    data = np.column_stack([log.t] + [getattr(log, g) for g in GROUPS])
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns(log.joints))
        w.writerows(data.tolist())
    return path


def read_log(path, joints):
    """The JointLog of a CSV in the layout above (ConfigError naming the file and the
    column or row at fault)."""
    lines = read_text(path, "LOG").splitlines()
    if not lines:
        raise ConfigError(f"LOG: {path} is empty; see the README's CSV layout")
    header = next(csv.reader(lines[:1]))
    want = columns(joints)
    missing = [c for c in want if c not in header]
    if missing:
        raise ConfigError(f"LOG: {path} has no column {missing[0]!r} ({len(missing)} missing); "
                          f"the layout is {', '.join(want[:3])}, ... (README, Calibration)")
    index = [header.index(c) for c in want]
    rows = []
    for k, row in enumerate(csv.reader(lines[1:]), start=2):
        try:
            rows.append([float(row[i]) for i in index])
        except (ValueError, IndexError):
            raise ConfigError(f"LOG: {path} line {k} is not a row of numbers") from None
    data = np.array(rows)
    if data.shape[0] < 100 or not np.all(np.isfinite(data)):
        raise ConfigError(f"LOG: {path} needs at least 100 finite rows (has "
                          f"{data.shape[0]}); log a longer excitation")
    if not np.all(np.diff(data[:, 0]) > 0):
        raise ConfigError(f"LOG: {path} time_s must increase strictly")
    n = len(joints)
    parts = [data[:, 1 + g * n:1 + (g + 1) * n] for g in range(len(GROUPS))]
    return JointLog(data[:, 0], *parts, joints=tuple(joints))
