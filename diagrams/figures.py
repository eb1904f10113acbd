"""The paper's Figs. 2-6 for a run, and the closed-loop eigenvalues (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import analysis as an  # noqa: E402
import models  # noqa: E402

NAMES = models.SHORT_NAMES


def _seven_panels(title, ylabel):
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    fig.suptitle(title)
    axes = axes.ravel()
    axes[-1].axis("off")
    for k in range(7):
        axes[k].set_title(NAMES[k])
        axes[k].set_ylabel(ylabel)
        axes[k].grid(alpha=0.3)
    for ax in axes[5:7]:
        ax.set_xlabel("time [s]")
    return fig, axes


def make_figures(result, out_dir):
    """Write joints.png, errors.png, torques.png, costs.png, eigenvalues.png; their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = result.t
    paths = []
    preset = result.config.preset

    fig, ax = _seven_panels(f"Joint trajectories ({preset} preset), cf. paper Fig. 2", "q [rad]")
    for k in range(7):
        ax[k].plot(t, result.q[:, k], color="tab:green", label="simulated")
        ax[k].plot(t, result.q_des[:, k], "--", color="tab:red", label="desired")
    ax[0].legend(loc="best")
    paths.append(_save(fig, out / "joints.png"))

    fig, ax = _seven_panels("Tracking errors e1 = q_des - q, cf. paper Fig. 3", "e1 [rad]")
    for k in range(7):
        ax[k].plot(t, result.e[:, k], color="tab:green", label="e1")
    ax[0].legend(loc="best")
    paths.append(_save(fig, out / "errors.png"))

    lim = np.array(list(result.metrics["effort_limit_nm"].values()))
    fig, ax = _seven_panels("Joint torques, cf. paper Fig. 4", "tau [N m]")
    for k in range(7):
        ax[k].plot(t, result.tau[:, k], color="tab:green", label="tau")
        for s in (-1, 1):
            ax[k].axhline(s * lim[k], color="k", ls=":", lw=1,
                          label="effort limit" if s == 1 else None)
    ax[0].legend(loc="best")
    paths.append(_save(fig, out / "torques.png"))

    fig, axc = plt.subplots(figsize=(8, 5))
    pred = result.metrics["cost_predicted_optimum"]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(result.J.shape[1]):
        axc.plot(t, result.J[:, i], color=colors[i], label=f"J_{i + 1}(t), player {i + 1}")
        axc.axhline(pred[i], color=colors[i], ls="--", label=f"optimum 1/2 e0' P_{i + 1} e0")
    axc.set_xlabel("time [s]")
    axc.set_ylabel("cost J_i [-]")
    axc.set_title("Players' costs, cf. paper Fig. 5")
    axc.grid(alpha=0.3)
    axc.legend(loc="lower right")
    paths.append(_save(fig, out / "costs.png"))

    sol = result.handles.solution
    A_cl = sol.A_cl if isinstance(sol, an.NashSolution) else result.handles.game.closed_loop(
        sol.K(0.0))
    w = np.linalg.eigvals(A_cl)
    fig, axe = plt.subplots(figsize=(6, 5))
    axe.scatter(w.real, w.imag, marker="x", color="tab:blue", label="eig(A_cl)")
    axe.axvline(0.0, color="k", lw=1)
    axe.set_xlabel("Re [1/s]")
    axe.set_ylabel("Im [1/s]")
    axe.set_title("Closed-loop eigenvalues of the error system"
                  + ("" if isinstance(sol, an.NashSolution) else " at t = 0"))
    axe.grid(alpha=0.3)
    axe.legend(loc="best")
    paths.append(_save(fig, out / "eigenvalues.png"))
    return paths


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
