"""Overlay figures of a comparison: tracking error per joint, torque, and the main columns."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from baxter_nash.diagrams.run.figures import _joint_panels, _save, joint_legend  # noqa: E402
from baxter_nash.diagrams.run.metrics import applied_torque  # noqa: E402
from baxter_nash.diagrams.studies.compare import WORLD_TITLES  # noqa: E402

BAR_COLUMNS = (("tracking_error_rms_after_settling_max_rad", "RMS error after 5 s [rad]", "log"),
               ("final_error_max_rad", "final error [rad]", "log"),
               ("peak_torque_nm", "peak torque [N m]", "linear"))


def _overlay(path, title, ylabel, names, runs, world, series, limits=None):
    joints = next(iter(runs.values())).scenario.arm_description.short_names
    fig, ax = _joint_panels(title, ylabel, joints)
    for name in names:
        run = runs.get((name, world))
        if run is None:
            continue
        y = series(run)
        for k in range(len(ax)):
            ax[k].plot(run.t, y[:, k], lw=1.0, label=name)
    if limits is not None:
        for k in range(len(ax)):
            for s in (-1, 1):
                ax[k].axhline(s * limits[k], color="k", ls=":", lw=1,
                              label="effort limit" if s == 1 else None)
    joint_legend(fig, ax)
    return _save(fig, path)


def _slug(world):
    return world.replace(" ", "_")


def _bars(path, rows, names, worlds):
    fig, axes = plt.subplots(1, len(BAR_COLUMNS), figsize=(4.5 * len(BAR_COLUMNS), 4.5))
    x = np.arange(len(names))
    width = 0.8 / len(worlds)
    for ax, (column, title, scale) in zip(axes, BAR_COLUMNS):
        for j, world in enumerate(worlds):
            values = [next((r[column] for r in rows if r["controller"] == n and r["world"] == world),
                           None) for n in names]
            heights = [np.nan if v is None or (scale == "log" and v <= 0) else v for v in values]
            ax.bar(x + j * width, heights, width, label=world)
        ax.set_xticks(x + 0.4 - width / 2)
        ax.set_xticklabels(names, rotation=35, ha="right", fontsize=7)
        ax.set_yscale(scale)
        ax.set_title(title)
        ax.grid(alpha=0.3, axis="y")
    axes[-1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return _save(fig, path)


def make_comparison_figures(comparison, rows, runs, out_dir):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = comparison.names()
    worlds = sorted({r["world"] for r in rows}, key=list(WORLD_TITLES).index)
    paths = []
    for world in worlds:
        first = next(run for (name, w), run in runs.items() if w == world)
        limits = first.loop.limits["effort"]
        paths.append(_overlay(out / f"errors_{_slug(world)}.png",
                              f"Tracking errors e1 = q_des - q, {WORLD_TITLES[world]}", "e1 [rad]",
                              names, runs, world, lambda r: r.e1))
        paths.append(_overlay(out / f"torques_{_slug(world)}.png",
                              f"Torques reaching the arm (tau_applied), {WORLD_TITLES[world]}",
                              "tau [N m]", names, runs, world, applied_torque, limits))
    paths.append(_bars(out / "summary.png", rows, names, worlds))
    return paths
