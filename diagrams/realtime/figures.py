"""The drive's figures: its loop timing and its tracking (as measured)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def drive_figures(series, report, directory):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    axes[0].plot(series["t_tick"], 1e3 * series["message_age"], lw=0.5)
    axes[0].set(xlabel="task time [s]", ylabel="joint state age [ms]",
                title="drive over LCM: age of the state it used")
    held = series["mode"] != 0
    axes[0].plot(series["t_tick"][held], 1e3 * series["message_age"][held], "r.", ms=2,
                 label="holding")
    axes[0].legend(loc="upper right")
    timing = report["timing"] or {}
    axes[1].axis("off")
    lines = [f"{k}: " + (", ".join(f"{a} {b:.3g}" for a, b in v.items())
                         if isinstance(v, dict) else f"{v:.4g}")
             for k, v in timing.items()]
    axes[1].text(0, 1, "loop timing (wall clock)\n" + "\n".join(lines), va="top",
                 family="monospace", fontsize=8)
    fig.tight_layout()
    paths.append(directory / "timing.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(series["t"], np.abs(series["q_des"] - series["q_measured"]), lw=0.8)
    ax.set(yscale="log", xlabel="task time [s]", ylabel="|q_des - q_measured| [rad]",
           title="drive over LCM: tracking as measured by the robot's encoders")
    fig.tight_layout()
    paths.append(directory / "tracking.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
