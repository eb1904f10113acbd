"""baxter-nash: the command line (run, stability, solve, compare, campaign, robot, drive,
excite, identify, info, schema).

Exit status: 0 done; 2 bad input (one line on stderr naming the option, field or file,
before any work starts); 3 the work ran but its result is not fine (a run that left the
joint limits or diverged, a failed Nash certificate); 130 interrupted (SIGINT or
SIGTERM), leaving nothing behind (but `drive`, which sends the hold command and writes
the run up to then, and `robot`, for which a signal is the normal end); 141 the output pipe closed early (`| head`): the work
stops as if interrupted, quietly.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import time
import warnings

EXIT_OK, EXIT_USAGE, EXIT_NOT_FINE, EXIT_INTERRUPTED = 0, 2, 3, 130
EXIT_BROKEN_PIPE = 141          # 128 + SIGPIPE, as a tool the signal ends


class CliError(Exception):
    """A user-facing failure: printed as one line, exit status 2."""


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived; the command cleans up and exits 130."""


def _version():
    import importlib.metadata
    try:
        return importlib.metadata.version("baxter-nash")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        print(f"{self.prog}: error: {message} (see --help)", file=sys.stderr)
        sys.exit(EXIT_USAGE)


def _shorthands(args, cfg):
    """The YAML overrides that --duration, --seed, --preset, --players and --horizon stand
    for, over the scenario `cfg` (the Nash ones apply to a Nash controller only)."""
    text = [f"{k}: {getattr(args, k)!r}" for k in ("duration", "seed")
            if getattr(args, k, None) is not None]
    nash = {k: getattr(args, k) for k in ("preset", "n_players", "horizon")
            if getattr(args, k, None) is not None}
    if nash:
        from baxter_nash.diagrams.controllers import Nash
        if not isinstance(cfg.controller, Nash):
            flags = ", ".join(f"--{'players' if k == 'n_players' else k}" for k in nash)
            raise CliError(f"{flags}: apply to the Nash controller, but the config selects "
                           f"!{type(cfg.controller).__name__}")
        fields = ", ".join(f"{k}: {v}" for k, v in nash.items())
        text.append(f"controller: !Nash {{{fields}}}")
    return text


def _scenario(args):
    """The scenario of --config (default: every default) with each --set override, then
    the shorthand options, applied over it (yaml_load_typed(data=..., defaults=...))."""
    from baxter_nash.diagrams.scenario import Scenario, apply_overrides, load_scenario
    sets = list(getattr(args, "set", None) or [])
    cfg = load_scenario(args.config, sets) if getattr(args, "config", None) else \
        apply_overrides(Scenario(), sets)
    return apply_overrides(cfg, _shorthands(args, cfg))


def _config_name(path, default="default"):
    """The name a file's outputs are filed under: its name without its extension."""
    from pathlib import Path
    return (Path(path).stem or default) if path else default


def _default_out(out, name):
    """--out as given (an empty one is refused later, naming it), else outputs/NAME."""
    return f"outputs/{name}" if out is None else out


def _count(n, noun):
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _check_positive(option, value):
    if value is not None and not (value > 0 and value < float("inf")):
        raise CliError(f"{option}: {value} is not a positive duration in s; give e.g. "
                       f"{option} 60")


def label_of_config(cfg):
    """The controller and the system it runs on, e.g. "Nash on the twin (the arm differs
    from the controller's model)"."""
    from baxter_nash.diagrams.controllers import label_of
    model = "" if cfg.exact_model else " (the arm differs from the controller's model)"
    return f"{label_of(cfg.controller)} on {cfg.hardware.name}{model}"


def _progress(stream=None):
    """Progress on stdout: redrawn in place on a terminal, plain lines in a pipe or log."""
    stream = stream or sys.stdout
    start = time.perf_counter()
    tty = stream.isatty()
    state = {"shown": False, "decile": 0}

    def report(t, duration):
        if tty:
            if time.perf_counter() - start > 1.0 or state["shown"]:
                state["shown"] = True
                end = "\n" if t >= duration else ""
                print(f"\r  simulated {t:5.1f} / {duration:.1f} s ({100 * t / duration:3.0f} %)",
                      end=end, file=stream, flush=True)
            return
        decile = int(10 * t / duration + 1e-9)
        if decile > state["decile"]:
            state["decile"] = decile
            print(f"  simulated {t:.1f} / {duration:.1f} s ({10 * decile} %)", file=stream,
                  flush=True)
    return report


def _quiet_drake():
    """Drake's INFO lines (e.g. 'Meshcat listening') mean nothing for an offline replay;
    Dask's own, of a campaign's cluster, only interleave with the progress."""
    logging.getLogger("drake").setLevel(logging.WARNING)
    logging.getLogger("distributed").setLevel(logging.ERROR)


def cmd_run(args):
    out = _default_out(args.out, _config_name(args.config))
    return _run_scenario(_scenario(args), out, args.overwrite, args.no_replay)


def _run_scenario(cfg, out, overwrite, no_replay):
    """Simulate a validated scenario and write every output of `run` into out."""
    from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
    from baxter_nash.diagrams.run.simulate import run_loop
    from baxter_nash.diagrams.run.metrics import compute_metrics
    from baxter_nash.diagrams.run.output_dir import StagedOutput
    from baxter_nash.diagrams.run.simulate import add_ideal_run
    from baxter_nash.diagrams.run.outputs import write_outputs

    with StagedOutput(out, overwrite) as staged:
        meshcat = None
        if not no_replay:
            from baxter_nash.diagrams.loop import replay
            meshcat = replay.start_meshcat()
        print(f"baxter-nash run: {label_of_config(cfg)}, {cfg.duration} s", flush=True)
        loop = build_closed_loop(cfg, meshcat=meshcat)
        result = run_loop(loop, progress=_progress())
        result.metrics = compute_metrics(result)
        if not cfg.hardware.is_ideal:
            print("  and the same scenario on the ideal arm, for comparison", flush=True)
        add_ideal_run(result)
        write_outputs(result, staged.stage, replay=meshcat is not None)
        staged.commit()
    m = result.metrics
    print(f"wrote {staged.target}: metrics.json, timeseries.npz, figures/"
          + ("" if no_replay else ", replay.html"))
    _print_kept(staged.target, staged.kept)
    print(f"  {cfg.hardware.name}: final error {m['final_error_max_rad']:.2e} rad, peak torque "
          f"{100 * m['peak_torque_fraction_of_limit']:.0f} % of its limit, real-time factor "
          f"{m['real_time_factor']:.1f}")
    if m["cost_final"] is not None:
        print("  costs J_i over the run beside the optimum of the regulation problem from e0 "
              "(1/2 e0' P_i e0, no desired motion): " + ", ".join(
                  f"J{i + 1} = {a:.6g} ({b:.6g})"
                  for i, (a, b) in enumerate(zip(m["cost_final"], m["cost_predicted_optimum"]))))
    if "block" in m:
        from baxter_nash.diagrams.world.contact import task_summary
        print(f"  task: {task_summary(m['block'])}")
    if not result.status.ok:
        s = result.status
        print(f"baxter-nash run: {s.status} at t = {s.time_s:.3f} s: {s.detail} (the outputs "
              "cover the run up to then)" if s.status != "task_failed" else
              f"baxter-nash run: task_failed: {s.detail}", file=sys.stderr)
        return EXIT_NOT_FINE
    return EXIT_OK


def _print_kept(target, kept):
    if kept:
        shown = ", ".join(kept[:4]) + (f" and {len(kept) - 4} more" if len(kept) > 4 else "")
        print(f"  kept your files in {target} (not written by baxter-nash): {shown}")


def _campaign_progress(stream=None):
    """Runs done, failures and the time left: in place on a terminal, else every 10 %."""
    stream = stream or sys.stdout
    tty = stream.isatty()
    state = {"decile": -1}

    def report(done, total, failed, left):
        eta = "" if left is None else f", {int(left // 60)}:{int(left % 60):02d} left"
        line = f"  {done} / {total} runs, {failed} not ok{eta}"
        if tty:
            width = 30
            bar = "#" * int(width * done / total)
            print(f"\r  [{bar:<{width}}]{line}", end="\n" if done >= total else "",
                  file=stream, flush=True)
            return
        decile = int(10 * done / total)
        if decile > state["decile"]:
            state["decile"] = decile
            print(line, file=stream, flush=True)
    return report


def _require_campaign_packages():
    try:
        import dask.distributed  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError as exc:
        raise CliError(f"campaign: needs dask[distributed] and pyarrow ({exc.name} is missing); "
                       "install them: pip install -e '.[campaign]'") from None


def _check_campaign_options(args):
    if args.run is not None:
        extra = [flag for flag, on in (("--workers", args.workers), ("--scheduler", args.scheduler),
                                       ("--resume", args.resume)) if on]
        if extra:
            raise CliError(f"{', '.join(extra)}: apply to the whole campaign, not to --run "
                           "(one run, in this process); drop them")
    elif args.no_replay:
        raise CliError("--no-replay: applies with --run (a campaign writes no replays); drop it")


def _campaign_one_run(plan, args):
    run = plan.run(args.run)
    shown = ", ".join(f"{k} = {v}" if isinstance(v, int) else f"{k} = {v:.6g}"
                      for k, v in run.values.items())
    print(f"baxter-nash campaign: run {run.index} of {plan.size}: {run.label}"
          f"{', ' + shown if shown else ''}", flush=True)
    out = _default_out(args.out, f"{_config_name(args.file)}-run-{run.index}")
    return _run_scenario(run.scenario, out, args.overwrite, args.no_replay)


def _campaign_interrupted(exc, plan, out):
    from baxter_nash.diagrams.campaign.store import read_results
    try:
        saved = len(read_results(out)) if os.path.isdir(out) else 0
    except Exception:
        saved = 0
    name = exc.args[0] if isinstance(exc, Interrupted) else "SIGINT"
    where = (f"{saved} of {plan.size} runs are saved in {out}; continue with --resume" if saved
             else "no run had finished; nothing was written")
    print(f"\nbaxter-nash campaign: interrupted ({name}); {where}", file=sys.stderr)
    return EXIT_INTERRUPTED


def _campaign_report(plan, result, out):
    from baxter_nash.diagrams.campaign.summary import outcome_table
    for t in outcome_table(plan, result.rows):
        task = f", {t['task_failed']} failed the task" if t["task_failed"] else ""
        print(f"  {t['controller']}: {t['ok']} / {t['runs']} ok, {t['within']} within "
              f"{plan.campaign.tolerance_rad:g} rad, {t['unstable']} unstable, {t['limits']} "
              f"left the limits{task}, {t['error']} errors")
    print(f"wrote {out}: results.parquet, summary.md, figures/ ({result.ran} runs in "
          f"{result.wall_time_s:.1f} s)")
    if any(r["status"] == "error" for r in result.rows):
        print("baxter-nash campaign: some runs raised (status error); see summary.md",
              file=sys.stderr)
        return EXIT_NOT_FINE
    return EXIT_OK


def cmd_campaign(args):
    _require_campaign_packages()
    from baxter_nash.diagrams.campaign.plan import load_campaign
    from baxter_nash.diagrams.campaign.run import run_campaign
    from baxter_nash.diagrams.campaign.summary import write_summary

    _check_campaign_options(args)
    from baxter_nash.diagrams.campaign.run import check_cluster_options
    check_cluster_options(args.workers, args.scheduler)
    print(f"baxter-nash campaign: reading {args.file} and checking every run's scenario",
          flush=True)
    plan = load_campaign(args.file)
    if args.run is not None:
        return _campaign_one_run(plan, args)
    out = _default_out(args.out, _config_name(args.file))
    where = f"the cluster at {args.scheduler}" if args.scheduler else \
        f"{args.workers or os.cpu_count()} local workers"
    points = _count(len(plan.points), "grid point")
    controllers = _count(len(plan.controllers), "controller")
    print(f"baxter-nash campaign: {_count(plan.size, 'run')} ({controllers}, "
          f"{points}, {_count(plan.campaign.samples, 'sample')}) on {where}", flush=True)
    try:
        result = run_campaign(plan, out, args.resume, args.overwrite, args.workers,
                              args.scheduler, progress=_campaign_progress())
    except (KeyboardInterrupt, Interrupted) as exc:
        return _campaign_interrupted(exc, plan, out)
    write_summary(plan, result.rows, result, out, args.file)
    return _campaign_report(plan, result, out)


def cmd_stability(args):
    from baxter_nash.diagrams.run.output_dir import StagedOutput
    from baxter_nash.diagrams.stability.report import (SCHEMA, format_report, stability_report,
                                                       write_report)

    cfg = _scenario(args)
    out = _default_out(args.out, f"{_config_name(args.config)}-stability.json")
    _check_positive("--check-delay", args.check_delay)
    with StagedOutput(out, args.overwrite, kind="file", schema=SCHEMA.rsplit("/", 1)[0]) as staged:
        print(f"baxter-nash stability: {label_of_config(cfg)}", flush=True)
        report = stability_report(cfg, margins=not args.no_margins, check_delay_s=args.check_delay,
                                  progress=lambda text: print(f"  {text}", flush=True))
        print(format_report(report))
        write_report(report, staged.stage)
        staged.commit()
    print(f"wrote {staged.target}")
    return EXIT_OK


def cmd_solve(args):
    from baxter_nash.diagrams.controllers import Nash
    from baxter_nash.diagrams.stability import solve_report as sr
    from baxter_nash.diagrams.run.departures import game_departures

    arm = _arm_of(args.arm)
    game, label, labels = sr.game_of_args(args, arm)
    report, sol = sr.solve_report(game, args.method, args.tol, args.max_iter, args.equilibria)
    paper = not args.game and arm.is_baxter and (args.preset or "paper") == "paper"
    deps = game_departures(Nash(preset="paper"), game, sol) if paper else ()
    print(sr.to_json(dict(report, departures=list(deps))) if args.json
          else sr.format_solve(report, label, labels, deps))
    if not report["certificate"]["ok"]:
        print("baxter-nash solve: the Nash certificate fails (see above)", file=sys.stderr)
        return EXIT_NOT_FINE
    return EXIT_OK


def cmd_compare(args):
    from baxter_nash.diagrams.studies import compare
    from baxter_nash.diagrams.run.output_dir import StagedOutput

    cmp = compare.load_comparison(args.config)
    out = _default_out(args.out, _config_name(args.config))
    with StagedOutput(out, args.overwrite) as staged:
        worlds = "; ".join(compare.WORLD_TITLES[w] for w, _ in compare.worlds_of(cmp))
        print(f"baxter-nash compare: {_count(len(cmp.controllers), 'controller')} on {worlds}",
              flush=True)
        rows, runs = compare.run_comparison(cmp, progress=lambda r: print(
            f"  {r['controller']} ({r['world']}): RMS after settling "
            f"{r['tracking_error_rms_after_settling_max_rad'] or float('nan'):.3g} rad, final "
            f"{r['final_error_max_rad']:.3g} rad", flush=True))
        margins = None
        if not args.no_margins:
            print("  margins of each design (model errors on the ideal arm, delay of the "
                  "design model)", flush=True)
            margins = {name: compare.margins_of(c, cmp.base)
                       for name, c in zip(cmp.names(), cmp.controllers)}
        compare.write_outputs(cmp, rows, runs, staged.stage, margins)
        staged.commit()
    print(compare.markdown(rows))
    if margins:
        print(compare.margins_markdown(margins))
    print(f"wrote {staged.target}: comparison.csv, comparison.md, config.yaml"
          + (", margins.json" if margins else "") + ", figures/")
    _print_kept(staged.target, staged.kept)
    return EXIT_OK


def cmd_design(args):
    from baxter_nash.diagrams.studies import design as ds
    from baxter_nash.diagrams.run.output_dir import StagedOutput

    cfg = ds.load_design(args.config)
    out = _default_out(args.out, _config_name(args.config))
    with StagedOutput(out, args.overwrite) as staged:
        print(f"baxter-nash design: NashIntegral for the box of {args.config}", flush=True)
        design, controller, report = ds.run_design(
            cfg, say=lambda text: print(f"  {text}", flush=True), simulate=not args.linear_only)
        ds.write_outputs(report, controller, staged.stage)
        staged.commit()
    print(ds.markdown(report))
    print(f"wrote {staged.target}: design.json, design.md, controller.yaml")
    _print_kept(staged.target, staged.kept)
    held = design.meets and all(report.get("verdicts", {}).values())
    if not held:
        print("baxter-nash design: the design misses a goal (see above)", file=sys.stderr)
        return EXIT_NOT_FINE
    return EXIT_OK


def cmd_excite(args):
    import json
    from baxter_nash.diagrams.identification import excite
    from baxter_nash.diagrams.identification.log import write_log
    from baxter_nash.diagrams.run.output_dir import StagedOutput

    _check_positive("--length", args.length)
    cfg = _scenario(args)
    out = _default_out(args.out, f"{_config_name(args.config)}-excitation")
    with StagedOutput(out, args.overwrite) as staged:
        traj, report = excite.excitation_trajectory(args.length, cfg.seed)
        print(f"baxter-nash excite: {report['waypoints']} waypoints over "
              f"{report['duration_s']:.1f} s, peak speed {100 * report['peak_speed_fraction']:.0f} "
              f"% and nominal torque {100 * report['peak_torque_fraction']:.0f} % of the limits, "
              f"regressor condition number {report['regressor_condition_number']:.2f}",
              flush=True)
        excite.write_trajectory(traj, staged.stage / "excitation.csv")
        if not args.no_run:
            print(f"  running it: {label_of_config(cfg)}", flush=True)
            write_log(excite.logged_excitation(cfg, traj), staged.stage / "log.csv")
        (staged.stage / "excitation.json").write_text(json.dumps(report, indent=1) + "\n")
        staged.commit()
    print(f"wrote {staged.target}: excitation.csv, excitation.json"
          + ("" if args.no_run else ", log.csv"))
    return EXIT_OK


def cmd_identify(args):
    import json
    from baxter_nash import models
    from baxter_nash.diagrams.identification.fit import (format_identification, hardware_yaml,
                                                          identify)
    from baxter_nash.diagrams.identification.log import read_log
    from baxter_nash.diagrams.run.output_dir import StagedOutput

    log = read_log(args.log, models.BAXTER.joint_names)
    out = _default_out(args.out, f"{_config_name(args.log)}-identified")
    with StagedOutput(out, args.overwrite) as staged:
        print(f"baxter-nash identify: {log.t.size} samples at {1.0 / log.period_s:g} Hz",
              flush=True)
        report, hardware = identify(log)
        (staged.stage / "identification.json").write_text(json.dumps(report, indent=1) + "\n")
        (staged.stage / "identified.yaml").write_text(hardware_yaml(hardware, args.log))
        staged.commit()
    print(format_identification(report, models.BAXTER.short_names))
    print(f"wrote {staged.target}: identified.yaml (run --config it), identification.json")
    return EXIT_OK


def _realtime_scenario(args):
    """The scenario, with --lcm-url over robot_interface.lcm_url."""
    sets = list(args.set or [])
    if args.lcm_url is not None:
        import json
        sets.append(f"robot_interface: {{lcm_url: {json.dumps(args.lcm_url)}}}")
    args.set = sets
    return _scenario(args)


def cmd_robot(args):
    from pydrake.lcm import DrakeLcm
    from baxter_nash.diagrams.realtime.outputs import write_robot_outputs
    from baxter_nash.diagrams.realtime.robot import check_robot_scenario, run_robot
    from baxter_nash.diagrams.realtime.runner import StopFlag
    from baxter_nash.diagrams.run.output_dir import StagedOutput
    serve = args.duration
    args.duration = None
    cfg = _realtime_scenario(args)
    _check_positive("--duration", serve)
    serve = serve if serve is not None else cfg.duration + 10.0
    check_robot_scenario(cfg)
    out = _default_out(args.out, _config_name(args.config) + "-robot")
    with StagedOutput(out, args.overwrite) as staged, StopFlag() as stop:
        lcm = DrakeLcm(cfg.robot_interface.lcm_url)
        run = run_robot(cfg, lcm, serve, stop, say=lambda m: print(m, flush=True))
        write_robot_outputs(run, staged.stage)
        staged.commit()
    how = f"stopped by {run.stopped_by}" if run.stopped_by else "done"
    print(f"robot: {how} after {run.simulator.get_context().get_time():.2f} s; wrote "
          f"{staged.target}: robot.json, timeseries.npz")
    return EXIT_OK


def cmd_drive(args):
    from pydrake.lcm import DrakeLcm
    from baxter_nash.diagrams.realtime.drive import run_drive
    from baxter_nash.diagrams.realtime.outputs import write_drive_outputs
    from baxter_nash.diagrams.realtime.robot import check_robot_scenario
    from baxter_nash.diagrams.realtime.runner import StopFlag
    from baxter_nash.diagrams.run.output_dir import StagedOutput
    cfg = _realtime_scenario(args)
    check_robot_scenario(cfg)
    out = _default_out(args.out, _config_name(args.config) + "-drive")
    with StagedOutput(out, args.overwrite) as staged, StopFlag() as stop:
        lcm = DrakeLcm(cfg.robot_interface.lcm_url)
        print(f"baxter-nash drive: {label_of_config(cfg)} over LCM, to t = {cfg.duration:g} s",
              flush=True)
        run = run_drive(cfg, lcm, stop, say=lambda m: print(m, flush=True))
        report, _ = write_drive_outputs(run, staged.stage)
        staged.commit()
    timing, m = report["timing"] or {}, report["measured"]
    print(f"wrote {staged.target}: drive.json, timeseries.npz, figures/")
    if timing:
        print(f"  loop: compute p50 {timing['compute_ms']['p50']:.3f} ms, p99 "
              f"{timing['compute_ms']['p99']:.3f} ms; {timing['misses_per_10k']:.1f} misses per "
              f"10^4 ticks; message age p50 {report['message_age_ms']['p50']:.2f} ms")
    print(f"  measured: final error {m['final_error_max_rad']:.2e} rad; held for "
          f"{report['ticks']['stale']} ticks on a stale state")
    if report["guard_trip"]:
        g = report["guard_trip"]
        print(f"baxter-nash drive: guard_tripped: {g['reason']} on joint {g['joint']} at t = "
              f"{g['time_s']:.3f} s; the arm was held from then", file=sys.stderr)
        return EXIT_NOT_FINE
    if run.stopped_by:
        print(f"baxter-nash drive: interrupted ({run.stopped_by}); sent the hold command; the "
              "outputs cover the run up to then", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def cmd_schema(args):
    from baxter_nash.diagrams.scenario import schema_reference
    sys.stdout.write(schema_reference())
    return EXIT_OK


def _arm_of(name):
    """The ArmDescription of --arm: baxter, or a robot of !Description."""
    from baxter_nash import models
    from baxter_nash.diagrams.arm import Description
    if name in (None, "baxter"):
        return models.BAXTER
    return Description(robot=name).validate("--arm").describe()


def _add_arm_option(p):
    from baxter_nash.models.arms import described_robots
    p.add_argument("--arm", choices=("baxter",) + described_robots(), default="baxter",
                   help="the arm (default baxter; the others need the [arms] extra)")


def cmd_info(args):
    from pydrake.multibody.plant import MultibodyPlant
    from baxter_nash import models

    description = _arm_of(args.arm)
    plant = MultibodyPlant(0.0)
    arm = models.add_arm_model(plant, description)
    plant.Finalize()
    lim = models.arm_limits(plant, arm, description)
    print(f"{description.name} arm: {plant.num_positions()} joints, "
          f"{plant.num_actuators()} actuators")
    print(f"{'joint':>6} {'name':>8} {'lower':>9} {'upper':>9} {'v max':>7} {'effort':>7} "
          f"{'damping':>9}")
    print(f"{'':>6} {'':>8} {'[rad]':>9} {'[rad]':>9} {'[rad/s]':>7} {'[N m]':>7} "
          f"{'[N m s]':>9}")
    for k, name in enumerate(description.joint_names):
        print(f"{description.short_names[k]:>6} {name:>8} {lim['lower'][k]:>9.4f} "
              f"{lim['upper'][k]:>9.4f} {lim['velocity'][k]:>7.2f} {lim['effort'][k]:>7.1f} "
              f"{lim['damping'][k]:>9.2f}")
    ctx = plant.CreateDefaultContext()
    for i in plant.GetBodyIndices(arm):
        b = plant.get_body(i)
        if b.default_mass() > 0:
            print(f"  {b.name():>22}: {b.default_mass():.5f} kg")
    print(f"  total arm mass: {plant.CalcTotalMass(ctx, [arm]):.5f} kg")
    return EXIT_OK


def _scenario_options(p):
    p.add_argument("--config", help="scenario YAML file (see scenarios/example.yaml)")
    p.add_argument("--set", action="append", metavar="YAML",
                   help="a YAML override applied over the config, e.g. --set 'duration: 8' "
                        "or --set 'hardware: {control_rate_hz: 500}' (repeatable; the options "
                        "below are shorthands of it)")
    p.add_argument("--preset", choices=["paper", "default"],
                   help="Nash game weights: 'paper' (verbatim, indefinite Q) or 'default' "
                        "(PSD Q); default from the config, else paper")
    p.add_argument("--duration", type=float, help="simulated time in s")
    p.add_argument("--seed", type=int, help="seed of the initial error (and of the twin)")
    p.add_argument("--players", dest="n_players", type=int, metavar="N",
                   help="Nash players: 2, or 3 (default preset)")
    p.add_argument("--horizon", choices=["infinite", "finite"],
                   help="Nash gains: constant (coupled AREs) or K_i(t) (coupled DREs)")


def _output_options(p, default, what=None, kind="directory"):
    p.add_argument("--out", default=default, help=f"output {what or kind}")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an earlier baxter-nash output in --out" if kind == "directory"
                   else "replace an existing report")


def _add_realtime(sub):
    for name, func, what in (
            ("robot", cmd_robot, "the twin as a robot in wall-clock time behind Baxter's "
                                 "torque-mode interface, over LCM"),
            ("drive", cmd_drive, "the scenario's controller in wall-clock time against a "
                                 "robot over LCM")):
        p = sub.add_parser(name, help=what)
        _scenario_options(p)
        p.add_argument("--lcm-url", help="the LCM bus (default robot_interface.lcm_url)")
        _output_options(p, None)
        p.set_defaults(func=func)


def _add_run(sub):
    p = sub.add_parser("run", help="simulate the pick-and-place and write every output")
    _scenario_options(p)
    _output_options(p, None, "directory (default outputs/<config name>, e.g. "
                          "outputs/pick_and_place; outputs/default without --config)")
    p.add_argument("--no-replay", action="store_true", help="skip the Meshcat replay")
    p.set_defaults(func=cmd_run)


def _add_stability(sub):
    p = sub.add_parser("stability", help="linearised and Lyapunov stability report")
    _scenario_options(p)
    _output_options(p, None, "file, a JSON report (default outputs/<config "
                          "name>-stability.json)", kind="file")
    p.add_argument("--no-margins", action="store_true", help="skip the model-error margins")
    p.add_argument("--check-delay", type=float, metavar="SECONDS",
                   help="on the twin, also simulate its loop this long at 0.9 and 1.1 times "
                        "the reported delay margin")
    p.set_defaults(func=cmd_stability)


def _add_solve(sub):
    p = sub.add_parser("solve", help="the Nash gains, value matrices, eigenvalues and "
                                     "certificate of a game")
    p.add_argument("--preset", choices=["paper", "default"],
                   help="a preset game (default: paper on Baxter, default on other arms)")
    p.add_argument("--players", dest="n_players", type=int, metavar="N",
                   help="players of the preset: 2, or 3 (default preset)")
    p.add_argument("--game", help="game file (YAML: A, B, Q, R, allow_indefinite)")
    p.add_argument("--method", default="auto", choices=["auto", "newton", "lyapunov", "dre"],
                   help="coupled-Riccati method (default auto)")
    p.add_argument("--tol", type=float, default=1e-12, help="relative residual target")
    p.add_argument("--max-iter", type=int, help="iteration limit of the method")
    p.add_argument("--equilibria", action="store_true", help="also list every equilibrium found")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    _add_arm_option(p)
    p.set_defaults(func=cmd_solve)


def _add_design(sub):
    p = sub.add_parser("design", help="choose NashIntegral's weights for an uncertainty box "
                                      "and check them by simulation")
    p.add_argument("--config", default="scenarios/design.yaml",
                   help="design YAML: the box (design:) and the scenario to check on (base:); "
                        "default scenarios/design.yaml")
    _output_options(p, None, "directory (default outputs/<config name>)")
    p.add_argument("--linear-only", action="store_true",
                   help="the linear design alone, without its Drake simulations")
    p.set_defaults(func=cmd_design)


def _add_compare(sub):
    p = sub.add_parser("compare", help="run every listed controller on the same scenario "
                                       "(ideal arm, and the twin when the base has hardware effects)")
    p.add_argument("--config", default="scenarios/compare.yaml",
                   help="comparison YAML: base: (a scenario), controllers: [...], labels: [...]")
    _output_options(p, None, "directory (default outputs/<config name>)")
    p.add_argument("--no-margins", action="store_true",
                   help="skip the model-error and delay margins")
    p.set_defaults(func=cmd_compare)


def _add_campaign(sub):
    p = sub.add_parser("campaign", help="thousands of perturbed runs on Dask (a local "
                                        "cluster by default)")
    p.add_argument("file", help="campaign YAML: base, controllers, vary, samples, seed")
    p.add_argument("--out", help="output directory (default outputs/<file name>; with --run "
                                 "outputs/<file name>-run-INDEX)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on an existing Dask cluster: its scheduler's address or file")
    p.add_argument("--resume", action="store_true",
                   help="continue the campaign in --out, skipping every finished run")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an earlier baxter-nash output in --out")
    p.add_argument("--run", type=int, metavar="INDEX",
                   help="reproduce one run alone, with every output of `run`")
    p.add_argument("--no-replay", action="store_true", help="with --run: skip the replay")
    p.set_defaults(func=cmd_campaign)


def build_parser():
    ap = _Parser(
        prog="baxter-nash",
        description="Feedback Nash differential-game tracking control of Baxter's left arm "
                    "(DSCC2020-23518) in Drake.")
    ap.add_argument("--version", action="version", version=f"baxter-nash {_version()}")
    sub = ap.add_subparsers(dest="command", required=True)
    for add in (_add_run, _add_stability, _add_solve, _add_compare, _add_design, _add_campaign,
                _add_realtime):
        add(sub)
    p = sub.add_parser("info", help="summary of the arm model")
    _add_arm_option(p)
    p.set_defaults(func=cmd_info)
    p = sub.add_parser("excite", help="an excitation trajectory for identification, run "
                                      "on the scenario's arm and logged as a robot would")
    p.add_argument("--config", help="scenario YAML file: its arm, hardware and controller "
                                    "run the excitation (a tracking controller)")
    p.add_argument("--set", action="append", metavar="YAML", help="a YAML override")
    p.add_argument("--seed", type=int, help="seed of the waypoints (and of the twin)")
    p.add_argument("--length", type=float, default=60.0, metavar="SECONDS",
                   help="the excitation's length (default 60 s)")
    p.add_argument("--no-run", action="store_true", help="only write the trajectory")
    _output_options(p, None, "directory (default outputs/<config name>-excitation)")
    p.set_defaults(func=cmd_excite)
    p = sub.add_parser("identify", help="fit the hardware levels (friction, gravity model, "
                                        "latency) from a joint-state log")
    p.add_argument("log", help="joint-state CSV (README, Calibration)")
    _output_options(p, None, "directory (default outputs/<log name>-identified)")
    p.set_defaults(func=cmd_identify)
    p = sub.add_parser("schema", help="every scenario field with its default, and each "
                                      "choice of the controller and world slots (YAML)")
    p.set_defaults(func=cmd_schema)
    return ap


def _on_signal(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


def main(argv=None):
    """The command line; a closed output pipe ends it quietly (EXIT_BROKEN_PIPE)."""
    try:
        return _main(argv)
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


def _main(argv):
    args = build_parser().parse_args(argv)
    from baxter_nash.analysis import GameSpecError, IndefiniteWeightWarning, NashSolveError
    from baxter_nash.diagrams.config.yaml_schema import ConfigError
    from baxter_nash.diagrams.loop.task import PlanningError
    from baxter_nash.diagrams.run.output_dir import OutputError
    from baxter_nash.diagrams.run.simulate import SimulationError
    from baxter_nash.models import ModelFileError

    warnings.simplefilter("ignore", IndefiniteWeightWarning)
    _quiet_drake()
    previous = signal.signal(signal.SIGTERM, _on_signal)
    prog = f"baxter-nash {args.command}"
    try:
        return args.func(args)
    except (CliError, ConfigError, GameSpecError, NashSolveError, ModelFileError,
            PlanningError, OutputError, SimulationError) as exc:
        print(f"{prog}: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return EXIT_USAGE
    except (KeyboardInterrupt, Interrupted) as exc:
        name = exc.args[0] if isinstance(exc, Interrupted) else "SIGINT"
        print(f"\n{prog}: interrupted ({name}); nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            raise
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
