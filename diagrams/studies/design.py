"""`baxter-nash design`: NashIntegral's weights chosen for an uncertainty box
(analysis.box_design), then checked by simulation: Drake's runs of the ideal arm at every
corner and on a seeded sample, the twin's run, and the twin's delay margin (Drake's
linearisation of its sampled loop) simulated on both sides of it.

    design:      the box (mass scale and payload ranges, link perturbation, the twin's
                 hardware: latency, lag, filter, friction, gravity residual) and goals
    base:        the scenario the design is checked on (its controller is replaced)
"""


import dataclasses
import itertools
from dataclasses import dataclass, field

import numpy as np

from baxter_nash import models
from baxter_nash.analysis import box_design as bd
from baxter_nash.analysis.alpha_choice import SETTLE_TIME_S
from baxter_nash.diagrams.arm import ArmDeviation, arm_plant
from baxter_nash.diagrams.config.validators import check_integer, check_number
from baxter_nash.diagrams.config.yaml_schema import ConfigError, load_typed, read_text
from baxter_nash.diagrams.controllers import Nash, NashIntegral
from baxter_nash.diagrams.hardware import Hardware
from baxter_nash.diagrams.loop.closed_loop import scenario_plan
from baxter_nash.diagrams.scenario import Scenario
from baxter_nash.diagrams.studies.design_model import SAMPLE_PERIOD_S, corner_model
from baxter_nash.systems.joint_friction import friction_torque

SDK_TOLERANCE_RAD = float(np.deg2rad(0.5))


@dataclass
class DesignGoals:
    """final_error_rad: on the ideal arm at every corner, at the run's end (the robustness
    campaign's median goal); rms_after_settling_rad: every joint, with the twin's
    friction and gravity residual, half the SDK's 0.5 deg (the rest for what the linear
    model leaves out: backlash, encoders, noise); torque_fraction: of every effort limit;
    delay_margin_factor: the largest stable command latency at least this times the
    twin's."""

    final_error_rad: float = 1e-4
    rms_after_settling_rad: float = SDK_TOLERANCE_RAD / 2
    torque_fraction: float = 0.9
    delay_margin_factor: float = 2.0

    def validate(self, p):
        check_number(f"{p}.final_error_rad", self.final_error_rad, 0.0, 1.0)
        check_number(f"{p}.rms_after_settling_rad", self.rms_after_settling_rad, 0.0, 1.0)
        check_number(f"{p}.torque_fraction", self.torque_fraction, 0.0, 1.0)
        check_number(f"{p}.delay_margin_factor", self.delay_margin_factor, 0.0, 100.0,
                     low_open=False)


@dataclass
class DesignBox:
    """The uncertainty box: mass_scale and payload_kg ranges [low, high] (their corners
    are designed for), link_perturbation (the twin's, and the seeded sample's), twin:
    the hardware whose latency, lag, filter, friction and gravity residual the design
    model carries (scenarios/design.yaml: the twin of baxter_twin.yaml; default: none);
    game: the players' Q and R before the design scales R; samples: seeded draws inside
    the box simulated besides the corners."""

    mass_scale: list[float] = field(default_factory=lambda: [0.8, 1.25])
    payload_kg: list[float] = field(default_factory=lambda: [0.0, 2.0])
    link_perturbation: float = 0.05
    twin: Hardware = field(default_factory=Hardware)
    game: Nash = field(default_factory=Nash)
    goals: DesignGoals = field(default_factory=DesignGoals)
    samples: int = 4
    seed: int = 22

    def validate(self, p, n_joints):
        for name, low, high in (("mass_scale", 0.01, 100.0), ("payload_kg", 0.0, 200.0)):
            r = getattr(self, name)
            if len(r) != 2 or not r[0] <= r[1]:
                raise ConfigError(f"{p}.{name}: {r!r} is invalid; give [low, high] with "
                                  "low <= high")
            for k, v in enumerate(r):
                check_number(f"{p}.{name}[{k}]", v, low, high, low_open=name == "mass_scale")
        check_number(f"{p}.link_perturbation", self.link_perturbation, 0.0, 0.5, low_open=False)
        self.twin.validate(f"{p}.twin", n_joints)
        NashIntegral(game=self.game).validate(f"{p}.game", n_joints)
        self.goals.validate(f"{p}.goals")
        check_integer(f"{p}.samples", self.samples, 0, 1000)
        check_integer(f"{p}.seed", self.seed, 0, 2**32 - 1)
        return self

    def corners(self):
        """[(mass_scale, payload_kg)]: the exact arm, then the box's corners."""
        return [(1.0, 0.0)] + list(itertools.product(self.mass_scale, self.payload_kg))

    def sample(self):
        """[(mass_scale, payload_kg, seed)]: seeded draws inside the box."""
        rng = np.random.default_rng(self.seed)
        return [(float(rng.uniform(*self.mass_scale)), float(rng.uniform(*self.payload_kg)),
                 int(rng.integers(2**31))) for _ in range(self.samples)]


@dataclass
class DesignConfig:
    design: DesignBox = field(default_factory=DesignBox)
    base: Scenario = field(default_factory=Scenario)

    def validate(self):
        self.base.validate()
        self.design.validate("design", self.base.n_joints)
        return self


def load_design(filename):
    cfg = load_typed(DesignConfig, read_text(filename), DesignConfig(), f"design {filename}")
    return cfg.validate()


def _causes(box: DesignBox):
    """The twin's causes the design model carries: its Coulomb friction on the desired
    speed (smoothed as the twin smooths it) and the robot's gravity residual (either
    sign)."""
    hw = box.twin
    causes = {}
    if hw.coulomb_friction_nm:
        fc = np.asarray(hw.coulomb_friction_nm, dtype=float)
        vs = hw.friction_smoothing_rad_s
        causes["friction"] = lambda arm, q, v: friction_torque(fc, 0.0, vs, v)
    if hw.gravity_model_error:
        causes["gravity_residual"] = lambda arm, q, v: hw.gravity_model_error * arm.gravity(q)
    return causes


def design_models(cfg: DesignConfig):
    """A CornerModel per corner of the box (the law without damping, which NashIntegral's
    default leaves to act)."""
    box, base = cfg.design, cfg.base
    traj = scenario_plan(base).trajectory
    times = np.arange(0.0, base.duration + 1e-9, SAMPLE_PERIOD_S)
    description = base.arm_description
    law = arm_plant(ArmDeviation(damping_scale=0.0), description=description)[0]
    n = traj.n
    e1 = -base.initial_error * np.ones(n)          # q(0) = q_des(0) + the largest error
    x0 = np.concatenate([np.zeros(n), e1, box.game.alpha * e1])
    causes = _causes(box)
    out = []
    for ms, pl in box.corners():
        arm = arm_plant(ArmDeviation(mass_scale=ms, payload_kg=pl), description=description)[0]
        out.append(corner_model(corner_label(ms, pl), law, arm, traj, times, box.game.alpha, x0,
                                causes, signed=("gravity_residual",)))
    return out


def corner_label(mass_scale, payload):
    return f"mass x{mass_scale:g}, payload {payload:g} kg"


def goals_of(cfg: DesignConfig):
    box, base = cfg.design, cfg.base
    g = box.goals
    return bd.Goals(final_error_rad=g.final_error_rad, rms_rad=g.rms_after_settling_rad,
                    settle_s=SETTLE_TIME_S, trajectory_end_s=base.trajectory_duration,
                    torque_fraction=g.torque_fraction,
                    effort_limits=_effort_limits(base.arm_description),
                    min_stable_command_latency_s=g.delay_margin_factor
                    * box.twin.command_latency_s)


def _effort_limits(description):
    plant, arm = arm_plant(ArmDeviation(), description=description)
    return models.arm_limits(plant, arm, description)["effort"]


def loop_of(hw: Hardware):
    age, _ = hw.latency_samples()
    return bd.Loop(actuator_hz=hw.torque_bandwidth_hz, filter_hz=hw.velocity_filter_hz,
                   age_s=age, period_s=hw.control_period)


def controller_of(design: bd.BoxDesign, game: Nash):
    return NashIntegral(game=game, r_scale=[float(s) for s in design.r_scale],
                        integral_weight=[float(w) for w in design.integral_weight])


def twin_world(cfg):
    box, base = cfg.design, cfg.base
    return dataclasses.replace(base, hardware=box.twin, plant=dataclasses.replace(
        base.plant, link_perturbation=box.link_perturbation))


def _sim_row(label, result, settle=False):
    m = result.metrics
    row = dict(case=label, status=result.status.status,
               final_error_max_rad=m["final_error_max_rad"],
               peak_torque_fraction_of_limit=m["peak_torque_fraction_of_limit"])
    if settle:
        row["tracking_error_rms_after_settling_rad"] = m["tracking_error_rms_after_settling_rad"]
        row["tracking_error_rms_after_settling_max_rad"] = max(
            v for v in m["tracking_error_rms_after_settling_rad"].values() if v is not None)
    return row


def simulated_checks(cfg, controller, say, delay_hold_s=6.0):
    """Drake's runs of the design: the ideal arm at every corner and on the seeded sample
    (final error, peak torque), the twin as configured and on the same seeded sample (RMS
    after settling, peak torque), and the twin's delay margin (Drake's linearisation)
    simulated at 0.9 and 1.1 times it."""
    from baxter_nash.diagrams.run.simulate import ideal_of, simulate
    from baxter_nash.diagrams.stability.sampled import linearize_twin, smooth_part
    from baxter_nash.diagrams.stability.delay_check import check_margin, motion_after_task
    box = cfg.design
    ideal = dataclasses.replace(ideal_of(cfg.base), controller=controller)
    rows = []
    cases = [(corner_label(ms, pl), ArmDeviation(mass_scale=ms, payload_kg=pl), ideal.seed)
             for ms, pl in box.corners()]
    drawn = [(f"sample {k}: " + corner_label(ms, pl) + f", links {box.link_perturbation:g}",
              ArmDeviation(mass_scale=ms, payload_kg=pl, link_perturbation=box.link_perturbation),
              seed) for k, (ms, pl, seed) in enumerate(box.sample())]
    for label, plant, seed in cases + drawn:
        say(f"simulating the ideal arm: {label}")
        rows.append(_sim_row(label, simulate(dataclasses.replace(ideal, plant=plant, seed=seed))))
    twin = dataclasses.replace(twin_world(cfg), controller=controller)
    twin_rows = []
    for label, plant, seed in [("the twin", twin.plant, twin.seed)] + drawn:
        say(f"simulating the twin: {label}")
        twin_rows.append(_sim_row(label, simulate(dataclasses.replace(twin, plant=plant,
                                                                      seed=seed)), settle=True))
    say("linearising the twin's sampled loop (Drake) for its delay margin")
    lin = linearize_twin(twin)
    margin = lin["largest_stable_command_latency_s"]
    checks = dict(without_left_out=[], twin=[], twin_floor=None)
    if margin:
        smooth, left = smooth_part(twin)
        say(f"simulating {_linearised_loop(left)} at 0.9 and 1.1 times its "
            f"{1e3 * margin:.0f} ms margin")
        checks["without_left_out"] = check_margin(smooth, margin, delay_hold_s)
        say("simulating the whole twin there, and at its own latency (its noise floor)")
        checks["twin"] = check_margin(twin, margin, delay_hold_s)
        floor, _ = motion_after_task(twin, box.twin.command_latency_s, delay_hold_s)
        checks["twin_floor"] = floor
    return dict(ideal=rows, twin=twin_rows,
                twin_delay_margin=dict(model=lin["model"], left_out=lin["left_out"],
                                       largest_stable_command_latency_s=margin,
                                       spectral_radius=lin["spectral_radius"],
                                       simulated_check=checks))


def _linearised_loop(left_out):
    """The loop the delay margin is linearised on, in words."""
    return f"the twin without {', '.join(left_out)}" if left_out else \
        "the twin (nothing left out)"


def _motion(check):
    """How a delay check's run moved once the task ended, or why it stopped."""
    if check["status"] != "ok":
        return f"the run stopped before the hold: {check['status']}"
    speeds = check["largest_speed_by_span"]
    return (f"largest joint speed, first / last quarter of the hold: {speeds[0]:.2g} / "
            f"{speeds[-1]:.2g} rad/s")


def verdicts(cfg, checks):
    """Each acceptance figure of the simulated checks against its goal. The delay margin
    is confirmed on the loop it linearises (the twin without the effects Drake cannot
    linearise: dies out at 0.9 times it, not at 1.1); the whole twin's motion there is
    reported beside its noise floor, not judged (friction and noise keep it moving at
    every latency)."""
    box = cfg.design
    limit = box.goals.torque_fraction
    ideal = checks["ideal"]
    twin = checks["twin"]
    margin = checks["twin_delay_margin"]
    need = box.goals.delay_margin_factor * box.twin.command_latency_s
    side = {c["factor"]: c["verdict"] for c in margin["simulated_check"]["without_left_out"]}
    return dict(
        ideal_final_error_within_goal=all(r["status"] == "ok" and r["final_error_max_rad"]
                                          <= box.goals.final_error_rad for r in ideal),
        ideal_peak_torque_within_limits=all(r["peak_torque_fraction_of_limit"] <= 1.0
                                            for r in ideal),
        twin_rms_within_sdk_tolerance=all(
            r["status"] == "ok" and r["tracking_error_rms_after_settling_max_rad"]
            <= SDK_TOLERANCE_RAD for r in twin),
        twin_peak_torque_within_goal=all(r["peak_torque_fraction_of_limit"] <= limit
                                         for r in twin),
        twin_delay_margin_within_goal=bool(margin["largest_stable_command_latency_s"]
                                           and margin["largest_stable_command_latency_s"] >= need),
        twin_delay_margin_confirmed_by_simulation=side.get(0.9) == "dies out"
        and side.get(1.1) == "does not die out")


def run_design(cfg, say=lambda text: None, simulate=True):
    """The box design (analysis.box_design.choose_box_design) on the config's design
    models, and, with simulate, its Drake checks: (design, report)."""
    say("linearising the true arm along the task at every corner of the box")
    corners = design_models(cfg)
    goals, loop = goals_of(cfg), loop_of(cfg.design.twin)
    game = cfg.design.game
    say(f"searching {len(bd.SHAPES)} shapes, each joint stiffened one level at a time")
    base_game = game.lq_game(prefix="design.game", arm=cfg.base.arm_description)
    design = bd.choose_box_design(base_game, game.alpha, corners, goals, loop)
    controller = controller_of(design, game)
    report = dict(box=_box_summary(cfg), goals=dataclasses.asdict(cfg.design.goals),
                  design=dict(shape=design.shape, r_scale=design.r_scale,
                              integral_weight=design.integral_weight, meets=design.meets,
                              largest_stable_command_latency_s=
                              design.largest_stable_command_latency_s),
                  linear=dict(model=LINEAR_MODEL, corners=design.corners),
                  search=design.search)
    if simulate:
        from baxter_nash.diagrams.studies.compare import MARGINS_MODEL, margins_of
        say("the design's model-error margins on the ideal arm (Drake's linearisation)")
        report["linear"]["model_error_margins"] = dict(
            model=MARGINS_MODEL, **margins_of(controller, cfg.base))
        report["simulated"] = simulated_checks(cfg, controller, say)
        report["verdicts"] = verdicts(cfg, report["simulated"])
    return design, controller, report


LINEAR_MODEL = ("the integral-augmented error system linearised along the task on the true "
                "arm of each corner under the law on the nominal model (input-gain error "
                "included), with the twin's Coulomb friction and gravity residual as "
                "disturbances, the worst initial error; delay margin at the held posture "
                "with the twin's actuator lag and velocity filter (continuous)")


def _box_summary(cfg):
    box = cfg.design
    hw = box.twin
    return dict(mass_scale=box.mass_scale, payload_kg=box.payload_kg,
                link_perturbation=box.link_perturbation,
                command_latency_s=hw.command_latency_s,
                torque_bandwidth_hz=hw.torque_bandwidth_hz,
                velocity_filter_hz=hw.velocity_filter_hz,
                coulomb_friction_nm=list(hw.coulomb_friction_nm),
                gravity_model_error=hw.gravity_model_error, samples=box.samples, seed=box.seed)


def controller_yaml(controller):
    """The `controller:` section `run` reads (scenario YAML), alone."""
    from baxter_nash.diagrams.scenario import section_yaml
    return section_yaml(Scenario(controller=controller), "controller")


def write_outputs(report, controller, stage):
    import json
    (stage / "design.json").write_text(json.dumps(report, indent=1, default=float) + "\n")
    (stage / "controller.yaml").write_text(
        "# The NashIntegral designed by `baxter-nash design` (design.json): use with\n"
        "#   baxter-nash run --config SCENARIO --set \"$(cat controller.yaml)\"\n"
        + controller_yaml(controller))
    (stage / "design.md").write_text(markdown(report))


def markdown(report):
    """The design's figures: per corner the linear prediction, then the simulated ones."""
    lines = [f"# NashIntegral for the box: shape c = {report['design']['shape']:g}, "
             f"meets the linear goals: {'yes' if report['design']['meets'] else 'no'}", "",
             f"Linear model: {report['linear']['model']}.", "",
             "| corner (linear model) | final error max (rad) | RMS after settling max (rad) "
             "| peak torque / limit | largest stable command latency (ms) |",
             "|---|---:|---:|---:|---:|"]
    for label, c in report["linear"]["corners"].items():
        dm = c["largest_stable_command_latency_s"]
        lines.append(f"| {label} | {max(c['final_error_rad']):.2e} | "
                     f"{max(c['tracking_error_rms_after_settling_rad']):.2e} | "
                     f"{max(c['peak_torque_fraction_of_limit']):.2f} | "
                     f"{'-' if dm is None else f'{1e3 * dm:.1f}'} |")
    m = report["linear"].get("model_error_margins")
    if m:
        lines += ["", f"Model-error margins on the ideal arm ({m['model']}): stable up to mass "
                  f"x{m.get('mass_scale_max') or float('nan'):.3g} or "
                  f"{m.get('payload_kg_max') or float('nan'):.3g} kg."]
    sim = report.get("simulated")
    if sim:
        lines += ["", "| simulated (Drake), ideal arm | status | final error max (rad) | "
                  "peak torque / limit |", "|---|---|---:|---:|"]
        lines += [f"| {r['case']} | {r['status']} | {r['final_error_max_rad']:.2e} | "
                  f"{r['peak_torque_fraction_of_limit']:.2f} |" for r in sim["ideal"]]
        lines += ["", "| simulated (Drake), twin | status | RMS after settling max (rad) | "
                  "peak torque / limit |", "|---|---|---:|---:|"]
        lines += [f"| {r['case']} | {r['status']} | "
                  f"{r['tracking_error_rms_after_settling_max_rad']:.2e} | "
                  f"{r['peak_torque_fraction_of_limit']:.2f} |" for r in sim["twin"]]
        dm = sim["twin_delay_margin"]
        lines += ["", "The twin's largest stable command latency (Drake's linearisation of the "
                  f"sampled loop): {1e3 * (dm['largest_stable_command_latency_s'] or 0):.0f} ms"]
        sc = dm["simulated_check"]
        for c in sc["without_left_out"]:
            lines.append(f"- {_linearised_loop(dm['left_out'])}, simulated at "
                         f"{c['latency_s'] * 1e3:.0f} ms ({c['factor']:g} x the margin): "
                         f"{c['verdict']} ({_motion(c)})")
        if sc["twin_floor"]:
            lines.append(f"- the whole twin at its own latency: {max(sc['twin_floor']):.2g} rad/s "
                         "at most over the hold (its noise floor)")
        for c in sc["twin"]:
            lines.append(f"- the whole twin at {c['latency_s'] * 1e3:.0f} ms: "
                         f"{max(c['largest_speed_by_span']):.2g} rad/s at most")
        lines += ["", "| verdict | holds |", "|---|---|"]
        lines += [f"| {k} | {'yes' if v else 'no'} |" for k, v in report["verdicts"].items()]
    return "\n".join(lines) + "\n"
