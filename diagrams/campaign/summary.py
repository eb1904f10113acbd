"""A campaign's summary.md and figures: outcomes per controller, the distributions of
RMS error and J_i / J_i*, a robustness map, and the worst runs with the command that
reproduces each."""

from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from baxter_nash.diagrams.run.figures import _save  # noqa: E402
from baxter_nash.diagrams.world import Contact  # noqa: E402

OUTCOMES = ("ok", "unstable", "limits", "task_failed", "error")
COLOURS = {"ok": "tab:green", "unstable": "tab:red", "limits": "tab:orange",
           "task_failed": "tab:purple", "error": "tab:gray"}
WORST_SHOWN = 10


def _values(rows, column):
    return np.array([np.nan if r.get(column) is None else float(r[column]) for r in rows])


def _by_controller(plan, rows):
    return {label: [r for r in rows if r["controller"] == label] for label in plan.labels}


def within_tolerance(row, tolerance):
    final = row.get("final_error_max_rad")
    return row["status"] == "ok" and final is not None and final < tolerance


def outcome_table(plan, rows):
    """Per controller: the count of each outcome and the error statistics."""
    table = []
    tol = plan.campaign.tolerance_rad
    for label, mine in _by_controller(plan, rows).items():
        counts = Counter(r["status"] for r in mine)
        final = _values(mine, "final_error_max_rad")
        rms = _values(mine, "tracking_error_rms_max_rad")
        ratios = [_values(mine, f"cost_ratio.{i}") for i in (1, 2, 3)]
        table.append(dict(
            controller=label, runs=len(mine), **{k: counts.get(k, 0) for k in OUTCOMES},
            within=sum(within_tolerance(r, tol) for r in mine),
            final_median=_quantile(final, 0.5), final_p90=_quantile(final, 0.9),
            final_max=_quantile(final, 1.0), rms_median=_quantile(rms, 0.5),
            cost_ratio_median=[_quantile(x, 0.5) for x in ratios if np.isfinite(x).any()]))
    return table


def _quantile(x, q):
    x = x[np.isfinite(x)]
    return float(np.quantile(x, q)) if x.size else None


def worst_runs(rows, count=WORST_SHOWN):
    """Failures first (error, unstable, limits, task failed), then the largest final
    errors."""
    rank = {"error": 0, "unstable": 1, "limits": 2, "task_failed": 3, "ok": 4}

    def key(r):
        final = r.get("final_error_max_rad")
        return rank[r["status"]], -(final if final is not None else np.inf)
    return sorted(rows, key=key)[:count]


def _value(x):
    return str(x) if isinstance(x, int) else f"{x:.4g}"


def _fmt(x, spec=".3g"):
    return "—" if x is None else format(x, spec)


def _outcome_lines(table, tol):
    lines = ["| controller | runs | ok | unstable | limits | task failed | error | within "
             f"{tol:g} rad | final error median / p90 / max [rad] | whole-run RMS error "
             "(worst joint) median [rad] | J_i/J_i* median |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---|"]
    for t in table:
        pct = {k: f"{t[k]} ({100 * t[k] / t['runs']:.0f} %)" if t["runs"] else "0"
               for k in OUTCOMES + ("within",)}
        ratio = ", ".join(_fmt(x) for x in t["cost_ratio_median"]) or "—"
        lines.append(f"| {t['controller']} | {t['runs']} | {pct['ok']} | {pct['unstable']} | "
                     f"{pct['limits']} | {pct['task_failed']} | {pct['error']} | {pct['within']} | "
                     f"{_fmt(t['final_median'])} / {_fmt(t['final_p90'])} / "
                     f"{_fmt(t['final_max'])} | {_fmt(t['rms_median'])} | {ratio} |")
    return lines


def _varied_lines(plan):
    lines = []
    for v in plan.campaign.vary:
        how = (f"values {list(v.values)}" if v.values is not None else
               f"grid {v.grid.start:g} to {v.grid.stop:g}, {v.grid.num} points"
               f"{' (log)' if v.grid.log else ''}" if v.grid is not None else
               f"!{type(v.distribution).__name__} "
               + ", ".join(f"{k} {x:g}" for k, x in vars(v.distribution).items()))
        lines.append(f"- `{v.field}`: {how}")
    if plan.campaign.reseed:
        lines.append("- `seed` (initial error, link perturbation, noise): drawn per sample")
    return lines


def _worst_lines(plan, rows, campaign_file, out_dir):
    lines = ["| run | controller | status | final error [rad] | varied values | reproduce |",
             "|---:|---|---|---:|---|---|"]
    for r in worst_runs(rows):
        values = ", ".join(f"{f} = {_value(r[f])}" for f in plan.varied_fields
                           if r.get(f) is not None)
        status = r["status"] + (f": {r['error']}" if r.get("error") else "")
        lines.append(f"| {r['index']} | {r['controller']} | {status} | "
                     f"{_fmt(r.get('final_error_max_rad'))} | {values} | "
                     f"`{plan.command(r['index'], campaign_file, out_dir)}` |")
    return lines


def _sessions_text(sessions):
    if not sessions:
        return "no runs were run"
    parts = [f"{s['runs']} runs on {s['workers']} workers in {s['wall_time_s']:.0f} s"
             for s in sessions]
    return ("run in one go: " if len(sessions) == 1 else "run in sessions: ") + "; ".join(parts)


def summary_markdown(plan, rows, result, campaign_file, out_dir):
    tol = plan.campaign.tolerance_rad
    errors = Counter(r["error"] for r in rows if r["status"] == "error")
    points = f"{len(plan.points)} grid point{'s' if len(plan.points) != 1 else ''}"
    lines = [f"# Campaign {campaign_file}", "",
             f"{len(rows)} runs of {plan.size}: {len(plan.controllers)} controllers, {points}, "
             f"{plan.campaign.samples} samples, seed {plan.campaign.seed}; "
             f"{_sessions_text(result.sessions)}.", "",
             "Varied:", *(_varied_lines(plan) or ["- nothing"]),
             "", "## Outcomes", "",
             "`ok`: ran to the end within the joint limits; `unstable`: diverged (a joint "
             "faster than 10 times its limit); `limits`: left the joint limits; `error`: the "
             f"run raised. Within tolerance: ok and a final error below {tol:g} rad.", "",
             *_outcome_lines(outcome_table(plan, rows), tol), "",
             "![outcomes](figures/outcomes.png)", "",
             "![distributions](figures/distributions.png)", ""]
    if _map_axes(plan):
        lines += ["![robustness map](figures/robustness_map.png)", ""]
    lines += ["## Worst runs", "", *_worst_lines(plan, rows, campaign_file, out_dir), ""]
    if errors:
        lines += ["## Errors", "", *(f"- {n} × {msg}" for msg, n in errors.most_common()), ""]
    return "\n".join(lines)


def _system(plan):
    """Which system the campaign's runs simulate, for the figures' titles."""
    base = plan.campaign.base
    arm = "the ideal arm" if base.hardware.is_ideal else "the twin"
    world = "contact world" if isinstance(base.world, Contact) else "welded world"
    return f"simulated (Drake) on {arm}, {world}"


def _outcomes_figure(plan, rows, path):
    table = outcome_table(plan, rows)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.6 * len(table)) + 2.0, 4.0), layout="constrained")
    x = np.arange(len(table))
    bottom = np.zeros(len(table))
    for k in OUTCOMES:
        frac = np.array([t[k] / max(t["runs"], 1) for t in table])
        ax.bar(x, frac, bottom=bottom, color=COLOURS[k], label=k)
        bottom += frac
    ax.plot(x, [t["within"] / max(t["runs"], 1) for t in table], "kD", label="within tolerance")
    ax.set_xticks(x)
    ax.set_xticklabels([t["controller"] for t in table], rotation=20, ha="right")
    ax.set_ylabel("fraction of runs")
    ax.set_ylim(0, 1.05)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_title(f"Outcome per controller\n({_system(plan)})", fontsize=10)
    return _save(fig, path)


def _ecdf(ax, x, label):
    """The empirical distribution of x, from 0 below its smallest value."""
    x = np.sort(x[np.isfinite(x) & (x > 0)])
    if x.size:
        ax.step(np.r_[x[0], x], np.r_[0.0, np.arange(1, x.size + 1) / x.size], where="post",
                label=label)


def _distributions_figure(plan, rows, path):
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 4.2), layout="constrained")
    for label, mine in _by_controller(plan, rows).items():
        _ecdf(a, _values(mine, "tracking_error_rms_max_rad"), label)
        for i in (1, 2, 3):
            _ecdf(b, _values(mine, f"cost_ratio.{i}"), f"{label}, J{i}")
    a.set(xscale="log", xlabel="whole-run RMS tracking error, worst joint [rad]",
          ylabel="fraction of runs at most", title="RMS error", ylim=(0, 1.02))
    fig.suptitle(_system(plan), fontsize=10)
    b.set(xscale="log", xlabel="J_i / J_i* (run's cost over the predicted optimum)",
          ylabel="fraction of runs at most", title="Costs against the Nash prediction",
          ylim=(0, 1.02))
    for ax in (a, b):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, path)


def _map_axes(plan):
    if plan.campaign.map:
        return tuple(plan.campaign.map)
    fields = [v.field for v in plan.campaign.vary]
    return tuple(fields[:2]) if len(fields) >= 2 else None


def _map_figure(plan, rows, path):
    xf, yf = _map_axes(plan)
    groups = _by_controller(plan, rows)
    fig, axes = plt.subplots(1, len(groups), figsize=(5.0 * len(groups) + 1.5, 5.0),
                             squeeze=False, layout="constrained")
    final_all = _values(rows, "final_error_max_rad")
    finite = final_all[np.isfinite(final_all) & (final_all > 0)]
    lo, hi = (np.log10(finite.min()), np.log10(finite.max())) if finite.size else (-6, 0)
    for ax, (label, mine) in zip(axes[0], groups.items()):
        ok = np.array([r["status"] == "ok" for r in mine], dtype=bool)
        x, y = _values(mine, xf), _values(mine, yf)
        final = _values(mine, "final_error_max_rad")
        colour = np.log10(np.maximum(final, 1e-300))
        style = dict(vmin=lo, vmax=hi, cmap="viridis")
        sc = ax.scatter(x[ok], y[ok], c=colour[ok], s=22, label="ok", **style)
        ax.scatter(x[~ok], y[~ok], c=colour[~ok], marker="x", s=30, label="not ok", **style)
        ax.set(xlabel=xf, ylabel=yf, title=label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    fig.colorbar(sc, ax=axes[0].tolist(), label="log10 final error [rad]")
    fig.suptitle(f"Robustness map: the final error of every run\n{_system(plan)}\n(o: ok; "
                 "x: left the limits, diverged or failed the task)", fontsize=10)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write_summary(plan, rows, result, out_dir, campaign_file):
    """summary.md and figures/ into out_dir; the paths written."""
    out = Path(out_dir)
    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    paths = [_outcomes_figure(plan, rows, figures / "outcomes.png"),
             _distributions_figure(plan, rows, figures / "distributions.png")]
    if _map_axes(plan):
        paths.append(_map_figure(plan, rows, figures / "robustness_map.png"))
    text = summary_markdown(plan, rows, result, campaign_file, out_dir)
    (out / "summary.md").write_text(text + "\n")
    return [out / "summary.md", *paths]
