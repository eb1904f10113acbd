"""The paper's Figs. 2-6 for a run, and the closed-loop eigenvalues (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import models  # noqa: E402

from .metrics import applied_torque  # noqa: E402

NAMES = models.ARM.short_names


def _joint_panels(title, ylabel, n=len(NAMES)):
    """One panel per joint, two columns, every panel with its own tick labels."""
    rows = -(-n // 2)
    fig, axes = plt.subplots(rows, 2, figsize=(11, 2.5 * rows), sharex=True)
    fig.suptitle(title)
    axes = axes.ravel()
    for ax in axes[n:]:
        ax.axis("off")
    for k in range(n):
        axes[k].set_title(NAMES[k])
        axes[k].set_ylabel(ylabel)
        axes[k].grid(alpha=0.3)
        axes[k].tick_params(labelbottom=True)
        axes[k].set_xlabel("time [s]")
    return fig, axes[:n]


def make_figures(result, out_dir):
    """Write joints.png, errors.png, torques.png, costs.png, eigenvalues.png; their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.t
    paths = []
    label = controller_label(result.scenario)

    fig, ax = _joint_panels(f"Joint trajectories ({label}), cf. paper Fig. 2", "q [rad]")
    for k in range(len(ax)):
        ax[k].plot(t, result.q[:, k], color="tab:green", label="simulated")
        ax[k].plot(t, result.q_des[:, k], "--", color="tab:red", label="desired")
    ax[0].legend(loc="best")
    paths.append(_save(fig, out / "joints.png"))

    fig, ax = _joint_panels("Tracking errors e1 = q_des - q, cf. paper Fig. 3", "e1 [rad]")
    for k in range(len(ax)):
        ax[k].plot(t, result.e1[:, k], color="tab:green", label="e1")
    ax[0].legend(loc="best")
    paths.append(_save(fig, out / "errors.png"))

    lim = result.loop.limits["effort"]
    tau = applied_torque(result)
    fig, ax = _joint_panels("Joint torques, cf. paper Fig. 4", "tau [N m]")
    for k in range(len(ax)):
        ax[k].plot(t, tau[:, k], color="tab:green", label="tau")
        for s in (-1, 1):
            ax[k].axhline(s * lim[k], color="k", ls=":", lw=1,
                          label="effort limit" if s == 1 else None)
    ax[0].legend(loc="best")
    paths.append(_save(fig, out / "torques.png"))

    if result.J is not None:
        paths.append(_costs_figure(result, out / "costs.png"))
    if result.loop.controller.design_A_cl is not None:
        paths.append(_eigenvalue_figure(result.loop.controller.design_A_cl,
                                        out / "eigenvalues.png",
                                        result.loop.controller.game is not None
                                        and result.loop.controller.game.solution.time_varying))
    return paths


def controller_label(scenario):
    c = scenario.controller
    name = type(c).__name__
    preset = getattr(c, "preset", None)
    if preset is not None and getattr(c, "weights", None) is None:
        return f"{name}, {preset} preset"
    return name


def _costs_figure(result, path):
    fig, axc = plt.subplots(figsize=(8, 5))
    pred = result.loop.controller.game.predicted_costs()
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(result.J.shape[1]):
        axc.plot(result.t, result.J[:, i], color=colors[i], label=f"J_{i + 1}(t), player {i + 1}")
        axc.axhline(pred[i], color=colors[i], ls="--", label=f"optimum 1/2 e0' P_{i + 1} e0")
    axc.set_xlabel("time [s]")
    axc.set_ylabel("cost J_i [-]")
    axc.set_title("Players' costs, cf. paper Fig. 5")
    axc.grid(alpha=0.3)
    axc.legend(loc="lower right")
    return _save(fig, path)


def _eigenvalue_figure(A_cl, path, at_t0):
    w = np.linalg.eigvals(A_cl)
    fig, axe = plt.subplots(figsize=(6, 5))
    axe.scatter(w.real, w.imag, marker="x", color="tab:blue", label="eig(A_cl)")
    axe.axvline(0.0, color="k", lw=1)
    axe.set_xlabel("Re [1/s]")
    axe.set_ylabel("Im [1/s]")
    axe.set_title("Closed-loop eigenvalues of the error system" + (" at t = 0" if at_t0 else ""))
    axe.grid(alpha=0.3)
    axe.legend(loc="best")
    return _save(fig, path)


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
