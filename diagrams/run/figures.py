"""The paper's Figs. 2-6 for a run, and the closed-loop eigenvalues (matplotlib, Agg).

A run on the twin is drawn as the paper draws its experiment: the twin ("experimental",
blue) over the ideal arm ("simulated", green, the same scenario and seed without the
hardware slot), the desired trajectory red dashed.
"""

from __future__ import annotations

import weakref
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from baxter_nash.diagrams.controllers import label_of  # noqa: E402
from baxter_nash.diagrams.run.metrics import applied_torque  # noqa: E402

EXPERIMENTAL, SIMULATED, DESIRED = "tab:blue", "tab:green", "tab:red"
_FIXED_MARGINS = weakref.WeakSet()     # figures whose margins _joint_panels set


def _joint_panels(title, ylabel, names):
    """One panel per joint (`names`), two columns, every panel with its own tick labels,
    and a free panel for the legend (`joint_legend`)."""
    n = len(names)
    rows = -(-(n + 1) // 2)
    fig, axes = plt.subplots(rows, 2, figsize=(11, 2.5 * rows), sharex=True)
    fig.suptitle(title)
    # Fixed margins for this fixed grid: a tight layout measures every tick label again
    # (half a second a figure, most of a short run's wall time).
    height = 2.5 * rows
    # (Not a layout engine either: with one, savefig lays every text out twice.)
    fig.subplots_adjust(left=0.08, right=0.985, top=1 - 0.85 / height, bottom=0.5 / height,
                        hspace=0.55, wspace=0.2)
    _FIXED_MARGINS.add(fig)
    axes = axes.ravel()
    for ax in axes[n:]:
        ax.axis("off")
    for k in range(n):
        axes[k].set_title(names[k], y=1.0)  # y given: no search for room above
        axes[k].set_ylabel(ylabel)
        axes[k].grid(alpha=0.3)
        axes[k].tick_params(labelbottom=True)
        axes[k].set_xlabel("time [s]")
    return fig, axes[:n]


def joint_legend(fig, ax):
    """The panels' legend in the free panel after the last joint's, over no curve."""
    handles, labels = ax[0].get_legend_handles_labels()
    spare = fig.axes[len(ax)]
    spare.legend(handles, labels, loc="center", fontsize=8)


def _runs(result, ideal):
    """(run, label, colour) pairs, the twin first when there is an ideal run to compare."""
    if ideal is None:
        return [(result, "simulated", SIMULATED)]
    return [(ideal, "simulated (ideal arm)", SIMULATED), (result, "experimental (twin)",
                                                           EXPERIMENTAL)]


def _per_joint_figure(path, title, ylabel, runs, series, extra=None):
    fig, ax = _joint_panels(title, ylabel, runs[0][0].scenario.arm_description.short_names)
    for run, label, colour in runs:
        y = series(run)
        for k in range(len(ax)):
            ax[k].plot(run.t, y[:, k], color=colour, lw=1.0, label=label)
    if extra:
        extra(ax)
    joint_legend(fig, ax)
    return _save(fig, path)


def make_figures(result, out_dir, ideal=None):
    """Write joints.png, errors.png, torques.png, costs.png (and costs_ideal.png with an
    ideal run), eigenvalues.png; their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = _runs(result, ideal)
    label = controller_label(result.scenario)
    lim = result.loop.limits["effort"]

    def desired(ax):
        for k in range(len(ax)):
            ax[k].plot(result.t, result.q_des[:, k], "--", color=DESIRED, lw=1.0, label="desired")

    def limits(ax):
        for k in range(len(ax)):
            for s in (-1, 1):
                ax[k].axhline(s * lim[k], color="k", ls=":", lw=1,
                              label="effort limit" if s == 1 else None)
    paths = [
        _per_joint_figure(out / "joints.png", f"Joint trajectories ({label}), cf. paper Fig. 2",
                          "q [rad]", runs, lambda r: r.q, desired),
        _per_joint_figure(out / "errors.png", "Tracking errors e1 = q_des - q, cf. paper Fig. 3",
                          "e1 [rad]", runs, lambda r: r.e1),
        _per_joint_figure(out / "torques.png", "Joint torques reaching the arm (after the "
                          "hardware: held, gravity-compensated, saturated, lagged), cf. paper "
                          "Fig. 4" if ideal is not None else "Joint torques (the controller's "
                          "command), cf. paper Fig. 4", "tau [N m]", runs, applied_torque, limits),
    ]
    if result.J is not None:
        title = "Players' costs on the twin, cf. paper Fig. 6" if ideal else \
            "Players' costs, cf. paper Fig. 5"
        paths.append(_costs_figure(result, out / "costs.png", title))
    if ideal is not None and ideal.J is not None:
        paths.append(_costs_figure(ideal, out / "costs_ideal.png",
                                   "Players' costs on the ideal arm, cf. paper Fig. 5"))
    design = result.loop.controller.design
    if design is not None:
        setup = result.loop.controller.setup
        paths.append(_eigenvalue_figure(design.A_cl, out / "eigenvalues.png",
                                        setup is not None and setup.solution.time_varying))
    return paths


def controller_label(scenario):
    """The figure title's controller: its label, and the hardware it ran on."""
    return f"{label_of(scenario.controller)}, on {scenario.hardware.name}"


def _costs_figure(result, path, title):
    fig, axc = plt.subplots(figsize=(11, 5))
    pred = result.loop.controller.setup.predicted_costs()
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in range(result.J.shape[1]):
        axc.plot(result.t, result.J[:, i], color=colors[i], label=f"J_{i + 1}(t), player {i + 1}")
        axc.axhline(pred[i], color=colors[i], ls="--",
                    label=f"1/2 e0' P_{i + 1} e0: optimum of the\nregulation problem from e0")
    axc.set_xlabel("time [s]")
    axc.set_ylabel("cost J_i [-]")
    axc.set_title(title)
    if not result.scenario.hardware.is_ideal:
        axc.set_yscale("log")
    axc.grid(alpha=0.3)
    axc.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return _save(fig, path)


def _eigenvalue_figure(A_cl, path, at_t0):
    w = np.linalg.eigvals(A_cl)
    fig, axe = plt.subplots(figsize=(6, 5))
    axe.scatter(w.real, w.imag, marker="x", color="tab:blue", label="eig(A_cl)")
    for z, count in coincident(w):
        axe.annotate(f"x{count}", (z.real, z.imag), textcoords="offset points", xytext=(6, 4),
                     fontsize=8, color="tab:blue")
    axe.axvline(0.0, color="k", lw=1)
    axe.set_xlabel("Re [1/s]")
    axe.set_ylabel("Im [1/s]")
    axe.set_title("Closed-loop eigenvalues of the error system" + (" at t = 0" if at_t0 else ""))
    axe.grid(alpha=0.3)
    axe.legend(loc="best")
    return _save(fig, path)


def coincident(w, rel_tol=1e-6):
    """[(eigenvalue, multiplicity)] of the eigenvalues that coincide (within rel_tol of
    the largest modulus), each group once."""
    scale = max(1.0, float(np.max(np.abs(w)))) * rel_tol
    groups = []
    for z in w:
        for g in groups:
            if abs(g[0] - z) <= scale:
                g[1] += 1
                break
        else:
            groups.append([z, 1])
    return [(z, c) for z, c in groups if c > 1]


def _save(fig, path):
    """Write the figure (laid out tightly unless its layout was set, or its margins
    fixed by `_joint_panels`) and close it."""
    if fig.get_layout_engine() is None and fig not in _FIXED_MARGINS:
        fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
