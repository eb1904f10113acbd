"""Hardening (issue 15): one test per class of defect. Each failing command must end with
its exact exit status, one line on stderr, and every directory exactly as before."""

import hashlib
import importlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from baxter_nash.diagrams import cli
from processes import sigint_default

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[1]


def tree(root):
    """Every path under root with its kind and content hash: 'exactly as before'."""
    root = Path(root)
    out = {}
    for p in sorted(root.rglob("*")):
        out[str(p.relative_to(root))] = "dir" if p.is_dir() else \
            hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def invoke(capsys, argv):
    try:
        code = cli.main(argv)
    except SystemExit as exc:           # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_fails_cleanly(capsys, where, argv, needles=(), code=2):
    """The command exits `code` with one stderr line holding every needle, and `where`
    is left exactly as it was."""
    before = tree(where)
    got, out, err = invoke(capsys, argv)
    lines = [line for line in err.splitlines() if line.strip()]
    assert got == code, (got, err)
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert tree(where) == before
    return lines[0]


@pytest.fixture
def work(tmp_path, monkeypatch):
    """An empty working directory (relative outputs land here)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def write(path, text):
    Path(path).write_text(text)
    return str(path)


# ---------------------------------------------------------------- data safety

def test_overwrite_replaces_only_this_tools_outputs(capsys, work):
    mine = work / "my_results"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    assert_fails_cleanly(capsys, work, ["run", "--no-replay", "--overwrite", "--out",
                                        str(mine)], ["not written by baxter-nash"])
    # the main job's own command line (scripts/run.sh) into a user's directory
    run_sh = (ROOT / "scripts" / "run.sh").read_text()
    assert "--overwrite" in run_sh and "--out" not in run_sh.split("baxter-nash run")[1]
    assert_fails_cleanly(capsys, work, ["run", "--config", str(ROOT / "scenarios" /
                                        "pick_and_place.yaml"), "--overwrite", "--out",
                                        str(mine)], ["not written by baxter-nash"])
    assert_fails_cleanly(capsys, work, ["run", "--out", "", "--overwrite"], ["--out: empty"])
    assert_fails_cleanly(capsys, work, ["stability", "--out", " "], ["--out: empty"])
    assert_fails_cleanly(capsys, work, ["campaign", write(work / "c.yaml", "seed: 1\n"),
                                        "--out", ""], ["--out: empty"])
    (work / "c.yaml").unlink()
    assert_fails_cleanly(capsys, work, ["run", "--out", str(mine / "thesis.tex")],
                         ["not a directory"])
    # an earlier output of ours is replaced
    out = work / "ours"
    for _ in range(2):
        code, _, _ = invoke(capsys, ["run", "--duration", "0.2", "--no-replay", "--overwrite",
                                     "--out", str(out)])
        assert code == 0
    assert (out / "metrics.json").exists() and (mine / "thesis.tex").read_text() == "years of work"


def _run_process(out, *extra, duration="200"):
    return subprocess.Popen([str(BIN / "baxter-nash"), "run", "--duration", duration,
                             "--no-replay", "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint_default)


def _wait_for_stage(parent, timeout=60):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if parent.is_dir() and any(".partial-" in p.name for p in parent.iterdir()):
            return True
        time.sleep(0.05)
    return False


@pytest.mark.wallclock
def test_two_runs_into_one_out_one_wins(work):
    out = work / "shared"
    first = _run_process(out, duration="100")     # long enough to outlast the second's start-up
    assert _wait_for_stage(work)
    second = _run_process(out, duration="4")
    err2 = second.communicate(timeout=120)[1]
    first.communicate(timeout=120)
    assert first.returncode == 0
    assert second.returncode == 2
    lines = err2.strip().splitlines()
    assert len(lines) == 1 and "another baxter-nash process is writing it" in lines[0], err2
    assert json.loads((out / "metrics.json").read_text())["config"]["duration"] == 100.0
    assert sorted(p.name for p in work.iterdir()) == ["shared"]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.wallclock
def test_an_interrupted_run_leaves_nothing_behind(work, signum):
    out = work / "a" / "b" / "run"
    proc = _run_process(out)
    assert _wait_for_stage(work / "a" / "b")
    time.sleep(0.5)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"interrupted ({signal.Signals(signum).name})" in lines[0], err
    assert list(work.iterdir()) == []


def test_stability_out_follows_the_run_rules(capsys, work, monkeypatch):
    from baxter_nash.diagrams.stability import report as sr
    existing = work / "report.json"
    existing.write_text("{}")

    def must_not_compute(*args, **kwargs):
        raise AssertionError("computed before checking --out")
    monkeypatch.setattr(sr, "stability_report", must_not_compute)
    assert_fails_cleanly(capsys, work, ["stability", "--out", str(existing)],
                         ["exists", "--overwrite"])
    assert_fails_cleanly(capsys, work, ["stability", "--out", str(work)], ["is a directory"])
    blocker = work / "report.json"
    assert_fails_cleanly(capsys, work, ["stability", "--out", str(blocker / "x.json")],
                         ["cannot create"])
    monkeypatch.undo()
    monkeypatch.chdir(work)
    code, _, _ = invoke(capsys, ["stability", "--preset", "default", "--no-margins", "--out",
                                 str(work / "new" / "dir" / "s.json")])
    assert code == 0 and json.loads((work / "new" / "dir" / "s.json").read_text())


# -------------------------------------------------- one line and exit 2, every bad input

BAD_INPUTS = {
    "malformed yaml": ("a: [1\n", "not valid YAML at line 2"),
    "scalar for a mapping": ("plant: 3\n", "plant: expected a mapping of ArmDeviation fields"),
    "scalar for weights": ("controller: !Nash {weights: hello}\n",
                           "controller.weights: expected a mapping of GameWeights"),
    "list for a number": ("duration: [1, 2]\n", "duration: expected a single float"),
    "unknown tag": ("hardware: !Twin {}\n", "hardware"),
    "not a number": ("seed: abc\n", "seed: 'abc' is not a number"),
    "infinite": ("duration: .inf\n", "duration"),
    "negative mass": ("plant: {mass_scale: -1}\n", "plant.mass_scale"),
    "alpha too large": ("controller: !Nash {alpha: 1.0e9}\n", "controller.alpha"),
    "accuracy": ("simulator_config: {accuracy: 0}\n", "simulator_config.accuracy"),
    "max step": ("simulator_config: {max_step_size: -1}\n", "simulator_config.max_step_size"),
    "integrator": ("simulator_config: {integration_scheme: magic}\n",
                   "simulator_config.integration_scheme"),
    "start time": ("simulator_config: {start_time: 5}\n", "simulator_config.start_time"),
    "time step": ("plant_config: {time_step: 1}\n", "plant_config.time_step"),
    "latency not whole": ("hardware: {control_rate_hz: 1000, command_latency_s: 0.0015}\n",
                          "hardware.command_latency_s"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_every_bad_config_is_one_line_and_exit_2(capsys, work, case):
    text, needle = BAD_INPUTS[case]
    config = write(work / "bad.yaml", text)
    for command in ("run", "stability"):
        assert_fails_cleanly(capsys, work, [command, "--config", config, "--out",
                                            str(work / "out")], [needle])


def test_bad_files_and_counts_are_one_line_and_exit_2(capsys, work):
    binary = work / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    number = write(work / "number.yaml", "3\n")
    cases = [
        (["run", "--config", str(binary)], "not a UTF-8 text file"),
        (["run", "--config", str(work / "missing.yaml")], "file not found"),
        (["run", "--config", str(work)], "is a directory"),
        (["run", "--config", number], "expected a mapping of Scenario fields"),
        (["solve", "--game", number], "expected a mapping with A, B"),
        (["solve", "--game", str(binary)], "binary"),
        (["solve", "--players", "3"], "--players: 3 is not offered by preset 'paper'"),
        (["solve", "--players", "0"], "--players: 0 is invalid"),
        (["solve", "--players", "-2"], "--players: -2 is invalid"),
        (["run", "--players", "0"], "controller.n_players: 0 is invalid"),
        (["run", "--duration", "nan"], "duration"),
        (["run", "--seed", "-1"], "seed"),
        (["run", "--duration", "abc"], "--duration"),
        (["solve", "--tol", "0"], "--tol"),
        (["solve", "--max-iter", "0"], "--max-iter"),
        (["campaign", number], "expected a mapping of Campaign fields"),
        (["campaign", write(work / "c.yaml", "seed: 1\n"), "--workers", "0"], "--workers: 0"),
    ]
    for argv, needle in cases:
        assert_fails_cleanly(capsys, work, argv, [needle])


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "---\n"])
def test_an_empty_or_comment_only_config_means_all_defaults(tmp_path, text):
    from baxter_nash.diagrams import Scenario, dump_scenario, load_scenario
    path = write(tmp_path / "empty.yaml", text)
    assert dump_scenario(load_scenario(path)) == dump_scenario(Scenario())


@pytest.mark.parametrize("word", ["yes", "no", "on", "1", "0", "'true'", "True1"])
def test_non_booleans_are_refused_where_a_boolean_belongs(capsys, work, word):
    for field, name in (("hardware: {saturation: %s}", "hardware.saturation"),
                        ("plant: {with_gripper: %s}", "plant.with_gripper"),
                        ("simulator_config: {use_error_control: %s}",
                         "simulator_config.use_error_control"),
                        ("world: !Contact {grasp: {payload_known: %s}}",
                         "world.grasp.payload_known")):
        config = write(work / "bad.yaml", (field % word) + "\n")
        assert_fails_cleanly(capsys, work, ["run", "--config", config], [name, "boolean"])


def test_options_that_do_not_apply_are_refused(capsys, work):
    game = write(work / "game.yaml", "A: [[0.5]]\nB: [[[1.0]], [[1.0]]]\nQ: [[[1.0]], "
                 "[[2.0]]]\nR: [[[[1.0]], [[0.1]]], [[[0.2]], [[2.0]]]]\n")
    idpd = write(work / "idpd.yaml", "controller: !InverseDynamicsPD {matched: {}}\n")
    campaign = write(work / "c.yaml", "seed: 1\n")
    cases = [
        (["solve", "--players", "2", "--game", game], "do not apply with --game"),
        (["solve", "--preset", "default", "--game", game], "do not apply with --game"),
        (["run", "--config", idpd, "--players", "2"], "apply to the Nash controller"),
        (["stability", "--config", idpd, "--horizon", "finite"], "apply to the Nash"),
        (["run", "--config", write(work / "ni.yaml", "controller: !NashIntegral {game: "
                                   "{latency_compensation: true}}\n")],
         "controller.game.latency_compensation: True is invalid"),
        (["campaign", campaign, "--no-replay"], "--no-replay: applies with --run"),
        (["campaign", campaign, "--run", "0", "--workers", "2"], "--workers"),
        (["campaign", campaign, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
         "--workers: applies to the local cluster"),
        (["campaign", campaign, "--resume", "--overwrite"], "choose one"),
    ]
    for argv, needle in cases:
        assert_fails_cleanly(capsys, work, argv, [needle])


def test_a_value_that_passes_validation_runs_or_fails_in_one_line(capsys, work, monkeypatch):
    """Each field at the ends of its range runs (exit 0, or 3 when the run is not fine);
    a simulator failure is one line naming the likely field."""
    extremes = ["simulator_config: {accuracy: 0.1, max_step_size: 1.0}",
                "simulator_config: {accuracy: 1.0e-12, max_step_size: 1.0e-4}",
                "plant: {mass_scale: 100.0}\ncontroller_model: {mass_scale: 100.0}",
                "plant: {mass_scale: 0.011}",
                "controller: !Nash {alpha: 25.0}", "log_period: 0.1",
                "initial_error: 0.5", "plant: {payload_kg: 200.0}"]
    for k, text in enumerate(extremes):
        config = write(work / f"edge{k}.yaml", text + "\nduration: 0.2\n")
        code, _, err = invoke(capsys, ["run", "--config", config, "--no-replay", "--out",
                                       str(work / f"edge{k}")])
        assert code in (0, 3), (text, err)
        assert len(err.strip().splitlines()) <= 1, err
    sim = importlib.import_module("baxter_nash.diagrams.run.simulate")

    def fails(*args):
        raise RuntimeError("IntegratorBase: step size 1e-300 is below the minimum\nmore")
    monkeypatch.setattr(sim, "advance_checked", fails)
    assert_fails_cleanly(capsys, work, ["run", "--duration", "0.2", "--no-replay", "--out",
                                        str(work / "failed")],
                         ["the simulation failed at t = 0 s", "simulator_config.accuracy"])


# ------------------------------------------------------------ no wrong number as fine

def test_too_short_logs_and_overruled_trajectory_durations_are_refused(capsys, work):
    for text, needle in (("duration: 0.01\n", "log_period: 0.01 is invalid"),
                         ("duration: 5\nlog_period: 6\n", "log_period: 6.0 is invalid"),
                         ("trajectory_duration: 3\n", "trajectory_duration: 3 s is shorter")):
        config = write(work / "bad.yaml", text)
        assert_fails_cleanly(capsys, work, ["run", "--config", config, "--no-replay", "--out",
                                            str(work / "out")], [needle])


def _metrics(path):
    return json.loads((Path(path) / "metrics.json").read_text())


def test_a_run_that_leaves_its_limits_or_diverges_is_stopped_and_reported(capsys, work):
    # (campaign scenarios/robustness.yaml, run 2: stopped on a logging instant, t = 1.45 s)
    heavy = write(work / "heavy.yaml", "controller: !Nash {preset: paper}\nplant: {mass_scale: "
                  "0.9743363759055554, payload_kg: 1.9098782416527218}\nseed: 355320592\n")
    # explicit Euler at 50 ms on the wrist's undamped-by-the-model joint friction
    blowup = write(work / "blowup.yaml", "duration: 3\nlog_period: 1.0\ncontroller_model: "
                   "{damping_scale: 0.0}\nsimulator_config: {integration_scheme: explicit_euler, "
                   "use_error_control: false, max_step_size: 0.05}\n")
    for config, status in ((heavy, "left_joint_limits"), (blowup, "diverged")):
        out = work / status
        code, _, err = invoke(capsys, ["run", "--config", config, "--no-replay", "--out",
                                       str(out)])
        m = _metrics(out)
        s = m["status"]
        assert code == 3 and s["status"] == status, (code, s)
        assert m["simulated_time_s"] == pytest.approx(s["time_s"])   # logged up to the stop
        t = np.load(out / "timeseries.npz")["t"]
        assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(s["time_s"])
        assert s["joint"] in ("S0", "S1", "E0", "E1", "W0", "W1", "W2") and s["time_s"] < 24
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"baxter-nash run: {status} at t =")


def test_the_spectral_abscissa_says_which_model_it_belongs_to(capsys, work):
    for text, same in (("", True), ("plant: {mass_scale: 1.05}\n", False)):
        out = work / f"run{int(same)}"
        config = write(work / "c.yaml", text + "duration: 0.2\n")
        assert invoke(capsys, ["run", "--config", config, "--no-replay", "--out",
                               str(out)])[0] == 0
        a = _metrics(out)["closed_loop_spectral_abscissa"]
        assert a["design"] < 0 and "nominal model" in a["design_model"]
        if same:
            assert a["actual"] == a["design"] and a["actual_model"].startswith("the same")
        else:
            assert a["actual"] is None and a["actual_model"].startswith("none")


def test_departures_describe_the_game_run_and_name_only_existing_modules(capsys, work):
    custom = write(work / "custom.yaml", "duration: 0.2\ncontroller: !Nash\n  weights:\n"
                   "    q11: [11, 9, 11, 8, 15, 10, 15]\n    r11: 5.0\n")
    for config, needle in ((custom, "Custom weights (controller.weights)"),
                           (write(work / "paper.yaml", "duration: 0.2\ncontroller: !Nash "
                                  "{preset: paper}\n"), "keeps Q verbatim")):
        out = work / Path(config).stem
        assert invoke(capsys, ["run", "--config", config, "--no-replay", "--out",
                               str(out)])[0] == 0
        text = (out / "departures.txt").read_text()
        assert needle in text
        for module in set(re.findall(r"\b((?:analysis|diagrams|systems|models)\.[a-z_]+)\b",
                                     text)):
            importlib.import_module(f"baxter_nash.{module}")     # every module named exists


def test_the_solver_target_is_settable_and_relative_to_the_conditioning(capsys, work,
                                                                         monkeypatch):
    code, out, _ = invoke(capsys, ["solve", "--tol", "1e-16", "--json"])
    cert = json.loads(out)["certificate"]
    assert code == 0 and cert["ok"]
    assert cert["tolerance"] == cert["residual_floor"] > 1e-16   # unreachable target floored
    assert cert["relative_residual"] <= cert["tolerance"]
    config = write(work / "tight.yaml", "controller: !Nash {tolerance: 1.0e-6, "
                   "max_iterations: 1}\n")
    from baxter_nash.diagrams import load_scenario
    nash = load_scenario(config).controller
    assert (nash.tolerance, nash.max_iterations) == (1e-6, 1)
    assert_fails_cleanly(capsys, work, ["solve", "--method", "newton", "--max-iter", "1"],
                         ["no stabilising solution"])
    from baxter_nash import analysis
    real = analysis.certify_nash

    def failing(*args, **kwargs):
        cert = real(*args, **kwargs)
        cert.deviation_never_lower = False
        return cert
    monkeypatch.setattr(analysis, "certify_nash", failing)
    assert_fails_cleanly(capsys, work, ["solve"], ["certificate fails"], code=3)


def test_equilibria_are_merged_when_numerically_equal(capsys):
    from baxter_nash.analysis import find_equilibria, games, same_equilibrium
    game = games.preset_game("default")
    found = find_equilibria(game, n_starts=8)
    again = find_equilibria(game, n_starts=24, seed=3)
    assert len(found) == len(again) >= 1        # more starts find the same ones once
    for i, a in enumerate(again):
        assert not any(same_equilibrium(a, b) for b in again[i + 1:])
    code, out, _ = invoke(capsys, ["solve", "--preset", "default", "--equilibria", "--json"])
    assert code == 0 and len(json.loads(out)["equilibria"]) == len(found)


def test_solve_prints_gains_values_eigenvalues_and_certificate_with_labels(capsys):
    code, out, _ = invoke(capsys, ["solve", "--preset", "default"])
    assert code == 0
    for needle in ("K_1 = R_11^-1 B_1' P_1", "K_2", "P_1:", "P_2:", "e1_S0", "e2_W2", "u1_1",
                   "Closed-loop eigenvalues", "Certificate:", "best_response_gap", "ok: True"):
        assert needle in out, needle
    code, out, _ = invoke(capsys, ["solve", "--preset", "default", "--json"])
    d = json.loads(out)
    assert np.array(d["K"]).shape == (2, 7, 14) and np.array(d["P"]).shape == (2, 14, 14)
    assert len(d["closed_loop_eigenvalues"]) == 14 and d["certificate"]["ok"]


# ------------------------------------------------------------------- small things

class _Stream:
    def __init__(self, tty):
        self.tty, self.text = tty, ""

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_redraws_on_a_terminal_and_prints_lines_in_a_pipe(monkeypatch):
    pipe, tty = _Stream(False), _Stream(True)
    for stream in (pipe, tty):
        report = cli._progress(stream)
        monkeypatch.setattr(time, "perf_counter", lambda: 1e9)   # past the first second
        for t in np.arange(1.0, 25.0, 1.0):
            report(float(t), 24.0)
        monkeypatch.undo()
    assert "\r" not in pipe.text and len(pipe.text.strip().splitlines()) == 10
    assert tty.text.count("\r") == 24 and tty.text.count("\n") == 1
    bar, lines = _Stream(True), _Stream(False)
    for stream in (bar, lines):
        report = cli._campaign_progress(stream)
        for done in range(1, 101):
            report(done, 100, 0, 1.0)
    assert bar.text.count("\r") == 100 and "\r" not in lines.text
    assert len(lines.text.strip().splitlines()) == 11      # the first run, then every 10 %


def test_the_command_line_is_quiet_documented_and_versioned(capsys, work):
    proc = subprocess.run([str(BIN / "baxter-nash"), "run", "--duration", "0.2", "--out",
                           str(work / "replayed")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "Meshcat" not in proc.stdout + proc.stderr and proc.stderr == ""
    assert (work / "replayed" / "replay.html").exists()
    m = _metrics(work / "replayed")
    assert set(m["versions"]) == {"baxter-nash", "drake", "numpy", "scipy", "malloc"}
    assert all(m["versions"].values())
    preloaded = "libtcmalloc" in os.environ.get("LD_PRELOAD", "")
    assert m["versions"]["malloc"] == ("tcmalloc" if preloaded else "glibc")
    code, out, _ = invoke(capsys, ["--version"])
    assert code == 0 and out.startswith("baxter-nash ")
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        for action in p._actions:
            if action.dest != "help":
                assert action.help, f"{name} {action.option_strings or action.dest}"


def test_every_figure_panel_has_tick_labels(monkeypatch, tmp_path):
    from baxter_nash.diagrams import load_scenario
    from baxter_nash.diagrams.run import figures
    from baxter_nash.diagrams.run.simulate import simulate_with_ideal
    from baxter_nash.diagrams.campaign import summary as campaign_summary
    from baxter_nash.diagrams.studies import compare_figures
    seen = []
    real = figures._save

    def check(fig, path):
        fig.canvas.draw()
        for ax in fig.axes:
            if not ax.get_visible() or ax.get_label() == "<colorbar>":
                continue
            xs = [t.get_text() for t in ax.get_xticklabels() if t.get_visible()]
            ys = [t.get_text() for t in ax.get_yticklabels() if t.get_visible()]
            assert any(xs) and any(ys), (path, ax.get_title())
        seen.append(Path(path).name)
        return real(fig, path)
    for module in (figures, compare_figures, campaign_summary):
        monkeypatch.setattr(module, "_save", check)
    twin = load_scenario(str(ROOT / "scenarios" / "baxter_twin.yaml"))
    import dataclasses
    result = simulate_with_ideal(dataclasses.replace(twin, duration=0.5))
    figures.make_figures(result, tmp_path / "figures", result.ideal)
    assert {"joints.png", "errors.png", "torques.png"} <= set(seen)
