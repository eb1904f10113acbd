"""`baxter-nash solve`: a game's Nash gains, value matrices, eigenvalues and certificate."""

from __future__ import annotations

import json

import numpy as np

from baxter_nash import analysis as an
from baxter_nash import models
from baxter_nash.analysis import games

from baxter_nash.diagrams.config.yaml_schema import ConfigError, read_text

GAME_KEYS = ("A", "B", "Q", "R", "allow_indefinite")


def load_game(path):
    """An LQGame from a YAML file with A, B (list of N), Q (list of N), R (N x N)."""
    import yaml
    text = read_text(path, "--game")
    try:
        data = yaml.safe_load(text)
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        tag = (exc.problem or "").partition("tag ")[2].strip("'")
        raise ConfigError(f"--game {path}: the type tag {tag} at line {mark.line + 1} belongs "
                          "to a scenario file, not a game file (A, B, Q, R, allow_indefinite); "
                          "for a scenario's game use baxter-nash stability --config") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise ConfigError(f"--game {path}: not valid YAML{where}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"--game {path}: expected a mapping with A, B (list of N matrices), "
                          f"Q (list of N), R (N x N nested list); got {type(data).__name__}")
    missing = [k for k in GAME_KEYS[:4] if k not in data]
    if missing:
        raise ConfigError(f"--game {path}: missing {', '.join(missing)} (a game file has A, B "
                          "(list of N matrices), Q (list of N), R (N x N nested list))")
    unknown = sorted(set(data) - set(GAME_KEYS))
    if unknown:
        raise ConfigError(f"--game {path}: unknown keys {unknown}; known: {', '.join(GAME_KEYS)}")
    flag = data.get("allow_indefinite", False)
    if not isinstance(flag, bool):
        raise ConfigError(f"--game {path}: allow_indefinite: {flag!r} is not a boolean; write "
                          "true or false")
    try:
        return an.LQGame(data["A"], data["B"], data["Q"], data["R"], allow_indefinite=flag)
    except an.GameSpecError as exc:
        raise ConfigError(f"--game {path}: {exc}") from None


def preset_labels(arm):
    names = arm.short_names
    return [f"e1_{j}" for j in names] + [f"e2_{j}" for j in names]


def game_of_args(args, arm=models.BAXTER):
    """(game, label, state labels) for the command's --game or --preset/--players, the
    presets on `arm`'s joints (the paper's preset is Baxter's)."""
    if args.game:
        if args.preset or args.n_players is not None:
            raise ConfigError("--preset/--players: do not apply with --game (the file gives "
                              "the game); drop them")
        game = load_game(args.game)
        return game, str(args.game), [f"x{k + 1}" for k in range(game.n)]
    preset = args.preset or ("paper" if arm.is_baxter else "default")
    if preset == "paper" and not arm.is_baxter:
        raise ConfigError(f"--preset: 'paper' is Baxter's game; on {arm.name} use --preset "
                          "default (its own per-joint weights)")
    players = 2 if args.n_players is None else args.n_players
    if players < 1:
        raise ConfigError(f"--players: {players} is invalid; a game needs at least one player")
    if players not in (2, 3) or (players == 3 and preset != "default"):
        raise ConfigError(f"--players: {players} is not offered by preset {preset!r} (2 "
                          "players, or 3 with --preset default)")
    game = games.preset_game(preset, n_players=players, q11=arm.q11, l11=arm.l11, q3=arm.q3)
    where = "" if arm.is_baxter else f" on {arm.name}"
    return game, f"preset {preset}{where}", preset_labels(arm)


def solve_report(game, method="auto", tol=1e-12, max_iter=None, equilibria=False):
    """Everything `solve` prints, as a JSON-ready dict."""
    try:
        sol = an.solve_nash_care(game, method=method, tol=tol, max_iter=max_iter)
    except ValueError as exc:
        raise ConfigError(str(exc).replace("max_iter", "--max-iter").replace("tol:", "--tol:"))
    cert = an.certify_nash(game, sol, tol=tol)
    w = np.linalg.eigvals(sol.A_cl)
    w = w[np.lexsort((w.imag, w.real))]
    report = dict(n=game.n, N=game.N, method=sol.method, iterations=sol.iterations,
                  K=[k.tolist() for k in sol.K], P=[p.tolist() for p in sol.P],
                  closed_loop_eigenvalues=[[z.real, z.imag] for z in w],
                  certificate=cert.as_dict())
    if equilibria:
        found = an.find_equilibria(game, tol=tol)
        report["equilibria"] = [dict(method=s.method, spectral_abscissa=s.spectral_abscissa,
                                     trace_P=[float(np.trace(p)) for p in s.P]) for s in found]
    return report, sol


def _matrix(name, M, rows, cols):
    """A labelled matrix; entries below 1e-12 of its largest are printed as 0."""
    M = np.asarray(M, dtype=float)
    M = np.where(np.abs(M) < 1e-12 * max(1e-300, float(np.max(np.abs(M)))), 0.0, M)
    width = max(10, max(len(c) for c in cols) + 2)
    lines = [f"{name}:", " " * 8 + "".join(f"{c:>{width}}" for c in cols)]
    for r, row in zip(rows, M):
        lines.append(f"{r:>8}" + "".join(f"{x:>{width}.5g}" for x in row))
    return lines


def format_solve(report, label, labels, departures=()):
    N = report["N"]
    lines = [f"Feedback Nash solution of {label}: n = {report['n']}, N = {N}, "
             f"method {report['method']}, {report['iterations']} iterations"]
    for i in range(N):
        K = np.asarray(report["K"][i])
        inputs = [f"u{i + 1}_{k + 1}" for k in range(K.shape[0])]
        lines += _matrix(f"K_{i + 1} = R_{i + 1}{i + 1}^-1 B_{i + 1}' P_{i + 1}", K, inputs, labels)
    for i in range(N):
        lines += _matrix(f"P_{i + 1}", report["P"][i], labels, labels)
    lines.append("Closed-loop eigenvalues (A - sum_i B_i K_i):")
    lines += [f"  {re:+.6f} {im:+.6f}j" for re, im in report["closed_loop_eigenvalues"]]
    lines.append("Certificate:")
    lines += [f"  {k}: {v}" for k, v in report["certificate"].items()]
    if departures:
        lines.append("Departures from the paper:")
        lines += [f"  - {d}" for d in departures]
    if "equilibria" in report:
        lines.append(f"Stabilising equilibria found: {len(report['equilibria'])}")
        lines += [f"  {e['method']}: spectral abscissa {e['spectral_abscissa']:.6g}, "
                  f"trace P = {e['trace_P']}" for e in report["equilibria"]]
    return "\n".join(lines)


def to_json(report):
    return json.dumps(report, indent=2)
