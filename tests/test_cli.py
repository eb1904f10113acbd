"""The command line: outputs, figures, and every error path (one line, exit status 2)."""

import json
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from baxter_nash.diagrams import cli

ROOT = Path(__file__).resolve().parents[1]


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run"
    assert cli.main(["run", "--preset", "default", "--duration", "6", "--no-replay",
                     "--out", str(out)]) == 0
    return out


def test_run_writes_every_output(quick_run):
    names = {p.name for p in quick_run.iterdir()}
    assert {"metrics.json", "timeseries.npz", "config.yaml", "figures"} <= names
    m = json.loads((quick_run / "metrics.json").read_text())
    assert m["schema"] == "baxter-nash/metrics/2" and m["config"]["controller"]["preset"] == "default"
    assert m["config"]["duration"] == 6.0
    assert not [p for p in quick_run.parent.iterdir() if ".partial-" in p.name]


@pytest.mark.parametrize("name", ["joints", "errors", "torques", "costs", "eigenvalues"])
def test_figures_exist_and_are_not_blank(quick_run, name):
    img = mpimg.imread(quick_run / "figures" / f"{name}.png")[..., :3]
    assert img.shape[0] > 300 and img.shape[1] > 400
    ink = np.mean(np.any(img < 0.9, axis=-1))      # share of non-white pixels
    assert 0.01 < ink < 0.9, ink
    coloured = np.mean((np.max(img, axis=-1) - np.min(img, axis=-1)) > 0.3)
    assert coloured > 0.001, "no coloured curve drawn"


def test_solve_prints_gains_and_certificate(capsys):
    code, out, _ = run_cli(capsys, "solve", "--preset", "paper")
    assert code == 0
    assert "K_1 = R_11^-1 B_1' P_1" in out and "best_response_gap" in out
    assert "ok: True" in out and "-2.3788" in out


def test_solve_game_file(capsys, tmp_path):
    f = tmp_path / "game.yaml"
    f.write_text("A: [[0.5]]\nB: [[[1.0]], [[1.0]]]\nQ: [[[1.0]], [[2.0]]]\n"
                 "R: [[[[1.0]], [[0.1]]], [[[0.2]], [[2.0]]]]\n")
    code, out, _ = run_cli(capsys, "solve", "--game", str(f), "--equilibria")
    assert code == 0 and "n = 1, N = 2" in out and "Stabilising equilibria found" in out


def test_stability_subcommand_writes_json(capsys, tmp_path):
    path = tmp_path / "stability.json"
    code, out, _ = run_cli(capsys, "stability", "--preset", "default", "--no-margins",
                           "--out", str(path))
    assert code == 0 and "stable (spectral abscissa" in out
    r = json.loads(path.read_text())
    assert r["equilibrium"]["eigenvalue_distance"] < 1e-6


def test_stability_of_the_contact_twin_linearises_its_loop_without_the_free_block(
        capsys, tmp_path):
    """The contact twin's report: its loop linearised in the welded world (the free
    block's quaternion has no linearisation about an unset state), stable at its latency."""
    path = tmp_path / "stability.json"
    code, out, _ = run_cli(capsys, "stability", "--config", str(ROOT / "scenarios" / "pick_and_place_twin.yaml"),
                           "--set", "controller: !Nash {preset: paper}", "--no-margins",
                           "--out", str(path))
    assert code == 0 and "linearised in the welded world" in out
    drake = json.loads(path.read_text())["twin"]["drake"]
    assert drake["applies"] and drake["stable"] and "free block left out" in drake["world"]
    assert drake["largest_stable_command_latency_s"] > drake["command_latency_s"]


def one_line_error(code, err, *needles):
    assert code == 2
    lines = [l for l in err.strip().splitlines() if l.strip()]
    assert len(lines) == 1, err
    for n in needles:
        assert n in lines[0], lines[0]


def test_unknown_preset(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["run", "--preset", "bogus"])
    _, err = capsys.readouterr()
    one_line_error(exc.value.code, err, "--preset", "bogus")


@pytest.mark.parametrize("text, needles", [
    ("presett: paper\n", ["presett", "unknown"]),
    ("duration: abc\n", ["duration", "not a number"]),
    ("seed: 1.5\n", ["seed", "not an integer"]),
    ("controller: !Nash {preset: bogus}\n", ["controller.preset: 'bogus' is invalid"]),
    ("duration: -2.0\n", ["duration: -2.0 is invalid"]),
    ("plant:\n  mass_scale: -1.0\n", ["plant.mass_scale"]),
    ("preset: paper\n", ["preset: unknown field of Scenario", "known fields: arm, controller"]),
    ("controller:\n  mass_scale: 1.1\n", ["controller.mass_scale: unknown field of Nash"]),
    ("controller: !Bogus {}\n", ["controller", "!Bogus", "!Nash"]),
])
def test_bad_config_file(capsys, tmp_path, text, needles):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    out = tmp_path / "never"
    code, _, err = run_cli(capsys, "run", "--config", str(f), "--out", str(out))
    one_line_error(code, err, *needles)
    assert not out.exists()


def test_missing_config_file(capsys, tmp_path):
    code, _, err = run_cli(capsys, "run", "--config", str(tmp_path / "nope.yaml"))
    one_line_error(code, err, "not found", "nope.yaml")


def test_unwritable_output_directory(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    code, _, err = run_cli(capsys, "run", "--no-replay", "--out", str(blocker / "sub" / "run"))
    one_line_error(code, err, "--out", "cannot create")


def test_non_empty_output_directory_needs_overwrite(capsys, tmp_path):
    (tmp_path / "keep.txt").write_text("mine")
    code, _, err = run_cli(capsys, "run", "--no-replay", "--out", str(tmp_path))
    one_line_error(code, err, "not empty", "--overwrite")
    assert (tmp_path / "keep.txt").read_text() == "mine"


def test_replay_failure_leaves_nothing_half_written(capsys, tmp_path, monkeypatch):
    from baxter_nash.diagrams.loop import replay

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(replay, "finish_replay", broken)
    out = tmp_path / "run"
    code, _, err = run_cli(capsys, "run", "--duration", "1", "--out", str(out))
    one_line_error(code, err, "replay", "No space left")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_bad_game_file(capsys, tmp_path):
    f = tmp_path / "g.yaml"
    f.write_text("A: [[0.5]]\nB: [[[1.0]]]\nQ: [[[-1.0]]]\nR: [[[[1.0]]]]\n")
    code, _, err = run_cli(capsys, "solve", "--game", str(f))
    one_line_error(code, err, "Q[0]: not positive semi-definite")
    f.write_text("A: [[0.5]]\n")
    code, _, err = run_cli(capsys, "solve", "--game", str(f))
    one_line_error(code, err, "missing B, Q, R")


def test_set_overrides_the_file_and_the_options_are_its_shorthands(tmp_path, capsys):
    """--set 'YAML' (repeatable) is applied over the config, as Drake's hardware_sim does;
    --duration and --preset give the same scenario as the --set they stand for."""
    from baxter_nash.diagrams.scenario import dump_scenario, load_scenario
    cfg = tmp_path / "twin.yaml"
    cfg.write_text("controller: !Nash {preset: paper}\nhardware: {control_rate_hz: 1000.0, "
                   "saturation: true}\nplant_config: {time_step: 0.001}\n")
    runs = {"set": ["--set", "duration: 0.3", "--set", "controller: !Nash {preset: default}",
                    "--set", "hardware: {saturation: false}"],
            "shorthand": ["--duration", "0.3", "--preset", "default",
                          "--set", "hardware: {saturation: false}"]}
    for name, argv in runs.items():
        code, _, err = run_cli(capsys, "run", "--config", str(cfg), *argv, "--no-replay",
                               "--out", str(tmp_path / name))
        assert code == 0, err
    a, b = (load_scenario(tmp_path / n / "config.yaml") for n in runs)
    assert dump_scenario(a) == dump_scenario(b)
    assert a.duration == 0.3 and a.controller.preset == "default"
    assert a.hardware.control_rate_hz == 1000.0 and not a.hardware.saturation   # merged
    code, _, err = run_cli(capsys, "run", "--config", str(cfg), "--set", "hardware: {rate: 1}",
                           "--out", str(tmp_path / "bad"))
    assert code == 2 and "hardware.rate: unknown field of Hardware" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "bad").exists()
