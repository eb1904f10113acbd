"""baxter-nash: the command-line front end (run, stability, solve, info)."""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

EXIT_USAGE = 2


class CliError(Exception):
    """A user-facing failure: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        print(f"{self.prog}: error: {message} (see --help)", file=sys.stderr)
        sys.exit(EXIT_USAGE)


def _config(args):
    from diagrams import ScenarioConfig, load_config
    cfg = load_config(args.config) if getattr(args, "config", None) else ScenarioConfig()
    changes = {k: getattr(args, k) for k in ("preset", "duration", "seed", "n_players",
                                             "horizon")
               if getattr(args, k, None) is not None}
    return dataclasses.replace(cfg, **changes).validate()


def _prepare_out(out, overwrite):
    out = Path(out).resolve()
    if out.exists() and not out.is_dir():
        raise CliError(f"--out: {out} exists and is not a directory; choose another path")
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise CliError(f"--out: {out} is not empty; pass --overwrite to replace it")
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"--out: cannot create {parent}: {exc.strerror}") from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CliError(f"--out: {parent} is not writable; choose a writable directory")
    return out


def _progress():
    start = time.perf_counter()
    shown = [False]

    def report(t, duration):
        if time.perf_counter() - start > 2.0 or shown[0]:
            shown[0] = True
            end = "\n" if t >= duration else ""
            print(f"\r  simulated {t:5.1f} / {duration:.1f} s ({100 * t / duration:3.0f} %)",
                  end=end, file=sys.stderr, flush=True)
    return report


def cmd_run(args):
    from analysis import presets
    from diagrams import simulate, write_outputs
    from diagrams.config import dump_config
    from diagrams.figures import make_figures

    cfg = _config(args)
    out = _prepare_out(args.out, args.overwrite)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)
    try:
        meshcat = None
        if not args.no_replay:
            from diagrams import replay
            meshcat = replay.start_meshcat()
        print(f"baxter-nash run: preset {cfg.preset}, {cfg.n_players} players, "
              f"{cfg.horizon} horizon, {cfg.duration} s", flush=True)
        result = simulate(cfg, meshcat=meshcat, progress=_progress())
        write_outputs(result, tmp)
        (tmp / "config.yaml").write_text(dump_config(cfg))
        if cfg.preset == "paper":
            (tmp / "departures.txt").write_text(
                "\n".join(f"- {line}" for line in presets.paper_departures(cfg.alpha)) + "\n")
        make_figures(result, tmp / "figures")
        if meshcat is not None:
            try:
                replay.finish_replay(result.handles, result, tmp / "replay.html")
            except OSError as exc:
                raise CliError(f"replay: could not be written: {exc}") from None
        if out.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.replace(out, trash / out.name)
            os.replace(tmp, out)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    m = result.metrics
    print(f"wrote {out}: metrics.json, timeseries.npz, figures/"
          + ("" if args.no_replay else ", replay.html"))
    print(f"  final error {m['final_error_max_rad']:.2e} rad, peak torque "
          f"{100 * m['peak_torque_fraction_of_limit']:.0f} % of its limit, costs "
          + ", ".join(f"J{i + 1} = {a:.6g} (optimum {b:.6g})" for i, (a, b) in
                      enumerate(zip(m["cost_final"], m["cost_predicted_optimum"])))
          + f", real-time factor {m['real_time_factor']:.1f}")
    return 0


def cmd_stability(args):
    from diagrams.stability import format_report, stability_report, write_report

    cfg = _config(args)
    path = Path(args.out)
    if not os.access(path.resolve().parent, os.W_OK):
        raise CliError(f"--out: {path.resolve().parent} is not writable")
    report = stability_report(cfg, margins=not args.no_margins)
    print(format_report(report))
    tmp = path.with_name(f".{path.name}.partial")
    write_report(report, tmp)
    os.replace(tmp, path)
    print(f"wrote {path}")
    return 0


def _load_game(path):
    import analysis as an
    from pydrake.common.yaml import yaml_load
    try:
        data = yaml_load(filename=str(path))
    except FileNotFoundError:
        raise CliError(f"--game: file not found: {path}") from None
    except RuntimeError as exc:
        raise CliError(f"--game {path}: {str(exc).splitlines()[0]}") from None
    missing = [k for k in ("A", "B", "Q", "R") if k not in (data or {})]
    if missing:
        raise CliError(f"--game {path}: missing {', '.join(missing)} (a game file has A, B "
                       "(list of N matrices), Q (list of N), R (N x N nested list))")
    unknown = set(data) - {"A", "B", "Q", "R", "allow_indefinite"}
    if unknown:
        raise CliError(f"--game {path}: unknown keys {sorted(unknown)}")
    return an.LQGame(data["A"], data["B"], data["Q"], data["R"],
                     allow_indefinite=bool(data.get("allow_indefinite", False)))


def cmd_solve(args):
    import numpy as np
    import analysis as an
    from analysis import presets

    if args.game:
        game = _load_game(args.game)
        label = str(args.game)
    else:
        game = presets.preset_game(args.preset or "paper", n_players=args.n_players or 2)
        label = f"preset {args.preset or 'paper'}"
    sol = an.solve_nash_care(game, method=args.method)
    cert = an.certify_nash(game, sol)
    np.set_printoptions(precision=5, suppress=True, linewidth=150)
    print(f"Feedback Nash solution of {label}: n = {game.n}, N = {game.N}, "
          f"method {sol.method}, {sol.iterations} iterations")
    for i, K in enumerate(sol.K):
        print(f"K_{i + 1} = R_{i + 1}{i + 1}^-1 B_{i + 1}' P_{i + 1}:\n{K}")
    print("Certificate:")
    for k, v in cert.as_dict().items():
        print(f"  {k}: {v}")
    if not args.game and (args.preset or "paper") == "paper":
        print("Departures from the paper:")
        for line in presets.paper_departures(solution=sol):
            print(f"  - {line}")
    if args.equilibria:
        found = an.find_equilibria(game)
        print(f"Stabilising equilibria found: {len(found)}")
        for s in found:
            print(f"  {s.method}: spectral abscissa {s.spectral_abscissa:.6g}, "
                  f"trace P = {[float(np.trace(p)) for p in s.P]}")
    return 0


def cmd_info(args):
    from pydrake.multibody.plant import MultibodyPlant
    import models

    plant = MultibodyPlant(0.0)
    arm = models.add_baxter_arm(plant)
    plant.Finalize()
    lim = models.arm_limits(plant, arm)
    print(f"Baxter left arm: {plant.num_positions()} joints, {plant.num_actuators()} actuators")
    print(f"{'joint':>6} {'name':>8} {'lower':>9} {'upper':>9} {'v max':>6} {'effort':>7} "
          f"{'damping':>8}")
    for k, name in enumerate(models.JOINT_NAMES):
        print(f"{models.SHORT_NAMES[k]:>6} {name:>8} {lim['lower'][k]:>9.4f} "
              f"{lim['upper'][k]:>9.4f} {lim['velocity'][k]:>6.2f} {lim['effort'][k]:>7.1f} "
              f"{lim['damping'][k]:>8.2f}")
    ctx = plant.CreateDefaultContext()
    for i in plant.GetBodyIndices(arm):
        b = plant.get_body(i)
        if b.default_mass() > 0:
            print(f"  {b.name():>22}: {b.default_mass():.5f} kg")
    print(f"  total arm mass: {plant.CalcTotalMass(ctx, [arm]):.5f} kg")
    return 0


def build_parser():
    ap = _Parser(
        prog="baxter-nash",
        description="Feedback Nash differential-game tracking control of Baxter's left arm "
                    "(DSCC2020-23518) in Drake.")
    sub = ap.add_subparsers(dest="command", required=True)

    def scenario(p):
        p.add_argument("--preset", choices=["paper", "default"],
                       help="game weights: 'paper' (verbatim, indefinite Q) or 'default' "
                            "(PSD Q); default from the config, else paper")
        p.add_argument("--config", help="scenario YAML file (see scenarios/example.yaml)")
        p.add_argument("--duration", type=float, help="simulated time in s")
        p.add_argument("--seed", type=int, help="seed of the initial error")
        p.add_argument("--players", dest="n_players", type=int, metavar="N",
                       help="2, or 3 (default preset)")
        p.add_argument("--horizon", choices=["infinite", "finite"],
                       help="constant gains (CARE) or K_i(t) from the DREs")

    p = sub.add_parser("run", help="simulate the pick-and-place and write every output")
    scenario(p)
    p.add_argument("--out", default="outputs/pick_and_place", help="output directory")
    p.add_argument("--overwrite", action="store_true", help="replace a non-empty --out")
    p.add_argument("--no-replay", action="store_true", help="skip the Meshcat replay")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("stability", help="linearised and Lyapunov stability report")
    scenario(p)
    p.add_argument("--out", default="stability.json", help="JSON report path")
    p.add_argument("--no-margins", action="store_true", help="skip the model-error bisection")
    p.set_defaults(func=cmd_stability)

    p = sub.add_parser("solve", help="print the Nash gains and certificate of a game")
    p.add_argument("--preset", choices=["paper", "default"])
    p.add_argument("--players", dest="n_players", type=int, metavar="N")
    p.add_argument("--game", help="game file (YAML: A, B, Q, R, allow_indefinite)")
    p.add_argument("--method", default="auto", choices=["auto", "newton", "lyapunov", "dre"])
    p.add_argument("--equilibria", action="store_true", help="also list every equilibrium found")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("info", help="summary of the arm model")
    p.set_defaults(func=cmd_info)
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    from analysis import GameSpecError, IndefiniteWeightWarning, NashSolveError
    from diagrams import ConfigError, PlanningError
    from models import ModelFileError

    warnings.simplefilter("ignore", IndefiniteWeightWarning)
    try:
        return args.func(args)
    except (CliError, ConfigError, GameSpecError, NashSolveError, ModelFileError,
            PlanningError) as exc:
        print(f"baxter-nash {args.command}: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        print(f"baxter-nash {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
