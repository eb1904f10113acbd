"""Controllers compared on the same scenario and seed: the ideal arm and, when the
scenario has a hardware section, the twin; and each linear-feedback design's margins.

A comparison file has a `base:` scenario (every scenario field but `controller:`, which
is refused: the list says what runs), a list `controllers:` of tagged controllers and
optional `labels:` for the tables, as a campaign file has. The worlds: the ideal arm
exactly modelled; the ideal arm with the base's plant error, when it has one; the twin,
when the base has a hardware effect.
"""

import csv
import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

from baxter_nash.analysis import sampled
from baxter_nash.analysis.alpha_choice import SETTLE_TIME_S

from baxter_nash.diagrams.config.yaml_schema import (ConfigError, dump_typed, load_typed,
                                                    mapping_keys, read_text)
from baxter_nash.diagrams.controllers import (Controller, InverseDynamicsPD, Nash, NashIntegral,
                                              PDGravity, TeamLQR, label_of)
from baxter_nash.diagrams.loop.closed_loop import controller_model_plant
from baxter_nash.diagrams.run.metrics import table_row
from baxter_nash.diagrams.run.simulate import ideal_of, simulate
from baxter_nash.diagrams.scenario import Scenario
from baxter_nash.diagrams.stability import equilibrium as eq

COLUMNS = ("controller", "world", "tracking_error_rms_after_settling_max_rad",
           "tracking_error_rms_max_rad", "tracking_error_max_rad",
           "final_error_max_rad", "peak_torque_nm", "control_energy", "cost_1", "cost_2",
           "time_saturated_s", "stable")


def _default_controllers():
    return [Nash(preset="paper"), InverseDynamicsPD(matched=Nash(preset="paper")),
            TeamLQR(game=Nash(preset="paper")), PDGravity(gains="rethink"),
            PDGravity(gains="matched"), NashIntegral()]


@dataclass
class Comparison:
    """A base scenario and the controllers to run on it (README, "Controllers compared")."""

    base: Scenario = field(default_factory=Scenario)
    controllers: list[Controller] = field(default_factory=_default_controllers)
    labels: list[str] = field(default_factory=list)

    def validate(self):
        if not self.controllers:
            raise ConfigError("controllers: the list is empty; name at least one controller")
        if self.labels and len(self.labels) != len(self.controllers):
            raise ConfigError(f"labels: {len(self.labels)} labels for {len(self.controllers)} "
                              "controllers; give one per controller, or none")
        for k, c in enumerate(self.controllers):
            c.validate(f"controllers[{k}]", self.base.n_joints)
        self.base.validate()
        if self.base.duration <= SETTLE_TIME_S:
            raise ConfigError(f"base.duration: {self.base.duration:g} is invalid; a comparison "
                              f"ranks the RMS error after settling (from {SETTLE_TIME_S:g} s), "
                              f"so make it longer than {SETTLE_TIME_S:g} s")
        return self

    def names(self):
        return list(self.labels) or [label_of(c) for c in self.controllers]


def load_comparison(filename):
    text = read_text(filename)
    line = mapping_keys(text, ("base",)).get("controller")
    if line is not None:
        raise ConfigError(f"base.controller: a comparison runs each of its controllers: list, "
                          f"not the base's (line {line}); move it into controllers:")
    cmp = load_typed(Comparison, text, Comparison(), f"comparison {filename}")
    return cmp.validate()


WORLD_TITLES = {"ideal": "the ideal arm, exactly modelled",
                "plant error": "the ideal arm with the plant error",
                "twin": "the twin"}


def worlds_of(comparison):
    """[(name, scenario)]: the exact ideal arm, the ideal arm with the plant error (if
    any), the twin (if any hardware effect)."""
    base = comparison.base
    worlds = [("ideal", ideal_of(base))]
    if base.hardware.is_ideal and not base.exact_model:
        worlds.append(("plant error", base))
    if not base.hardware.is_ideal:
        worlds.append(("twin", base))
    return worlds


def row_of(name, world, metrics):
    """The comparison's row of a run (its columns from run.metrics.table_row)."""
    r = table_row(metrics)
    cost = r["cost_final"] or [None, None]
    return dict(controller=name, world=world,
                tracking_error_rms_after_settling_max_rad=r[
                    "tracking_error_rms_after_settling_max_rad"],
                tracking_error_rms_max_rad=r["tracking_error_rms_max_rad"],
                tracking_error_max_rad=r["tracking_error_max_rad"],
                final_error_max_rad=r["final_error_max_rad"],
                peak_torque_nm=r["peak_torque_max_nm"],
                control_energy=r["control_energy_torque_n2m2s"],
                cost_1=cost[0], cost_2=cost[1] if len(cost) > 1 else None,
                time_saturated_s=r["time_saturated_s"], stable=r["status"] == "ok")


def run_comparison(comparison, progress=None):
    """(rows, runs): one row per controller and world, and the runs by (name, world)."""
    rows, runs = [], {}
    for world, scenario in worlds_of(comparison):
        for name, controller in zip(comparison.names(), comparison.controllers):
            run = simulate(dataclasses.replace(scenario, controller=controller))
            runs[(name, world)] = run
            rows.append(row_of(name, world, run.metrics))
            if progress:
                progress(rows[-1])
    return rows, runs


def margins_of(controller, scenario, delay=True):
    """The model-error margins of a linear-feedback controller on the ideal arm: the
    largest mass scale and payload kept stable, the largest keeping the held posture
    within eq.SAG_RAD, and its design's delay margin (analysis.sampled)."""
    exact = dataclasses.replace(eq.exact_counterpart(scenario), controller=controller)
    out = {}
    for sag, suffix in ((None, ""), (eq.SAG_RAD, "_within_sag")):
        for key, (value, bracketed, _) in eq.model_error_margins(exact, sag).items():
            out[f"{key}_max{suffix}"] = value if bracketed else None
    if delay:
        design = controller.design(controller_model_plant(exact), exact.duration,
                                   exact.arm_description)
        out["design_delay_margin_s"] = (None if design is None else
                                        sampled.continuous_delay_margin(design.A, design.B,
                                                                        design.K))
    return out


MARGINS_MODEL = ("model errors: Drake's linearisation of the ideal arm (continuous) at the "
                 "held posture, its masses scaled or a payload added; design_delay_margin_s: "
                 "the design's linear error system (continuous, exact model) with a pure "
                 "delay, not the twin's loop (for that, `baxter-nash stability` on the twin)")


def write_csv(rows, path):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: ("" if r[k] is None else r[k]) for k in COLUMNS})
    return path


def _cell(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def markdown(rows, columns=COLUMNS):
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(r[c]) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def margins_markdown(margins):
    cols = ("controller", "mass_scale_max", "payload_kg_max", "mass_scale_max_within_sag",
            "payload_kg_max_within_sag", "design_delay_margin_s")
    rows = [dict(controller=name, **m) for name, m in margins.items()]
    return markdown(rows, cols) + ("\n\n(None: stable up to the search bound, x64 mass or "
                                   "200 kg; the within-sag margins keep the held posture "
                                   f"within {eq.SAG_RAD} rad of q_des. Models: {MARGINS_MODEL}.)")


def write_outputs(comparison, rows, runs, out_dir, margins=None):
    """comparison.csv, comparison.md, figures/ (and margins in the Markdown)."""
    from baxter_nash.diagrams.studies.compare_figures import make_comparison_figures
    out = Path(out_dir)
    paths = [write_csv(rows, out / "comparison.csv")]
    text = "# Controllers compared\n\n" + markdown(rows) + "\n"
    if margins:
        text += ("\n## Margins of each design (model errors on the ideal arm, Drake; delay of "
                 "the design model)\n\n" + margins_markdown(margins) + "\n")
    (out / "comparison.md").write_text(text)
    (out / "config.yaml").write_text(dump_typed(comparison))
    paths += [out / "comparison.md", out / "config.yaml"]
    if margins:
        (out / "margins.json").write_text(json.dumps(
            dict(schema="baxter-nash/compare-margins/1", models=MARGINS_MODEL,
                 sag_limit_rad=eq.SAG_RAD, controllers=margins), indent=1) + "\n")
        paths.append(out / "margins.json")
    paths += make_comparison_figures(comparison, rows, runs, out / "figures")
    return paths

