"""Every number means one thing, every verdict names its system, no user file is ever
destroyed, and bad input gets one line (issue 20): a test per class, each asserting the
exact exit status, one stderr line and the directory or file left exactly as before."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from baxter_nash import models
from baxter_nash.diagrams import cli
from baxter_nash.diagrams.run import output_dir as od
from processes import sigint_default

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
BAXTER_NASH = Path(sys.executable).with_name("baxter-nash")


def snapshot(path):
    """{relative path: (sha256, mode)} of everything under path (or of the file)."""
    path = Path(path)
    if not path.exists():
        return None
    if path.is_file():
        return {".": (hashlib.sha256(path.read_bytes()).hexdigest(), path.stat().st_mode)}
    out = {}
    for p in sorted(path.rglob("*")):
        key = p.relative_to(path).as_posix()
        out[key] = ((hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"),
                    p.stat().st_mode)
    return out


def run_cli(capsys, *argv):
    """(exit status, stdout, the non-empty stderr lines) of the command in this process."""
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, [line for line in err.splitlines() if line.strip()]


def assert_refused(capsys, argv, where, starts):
    """Exit 2, one stderr line beginning `starts`, `where` exactly as before."""
    before = snapshot(where)
    code, _, err = run_cli(capsys, *argv)
    assert code == cli.EXIT_USAGE, err
    assert len(err) == 1 and err[0].startswith(starts), err
    assert snapshot(where) == before
    return err[0]


# Files ----------------------------------------------------------------------------------

def _ours(directory, files):
    directory.mkdir(parents=True, exist_ok=True)
    for name in files:
        (directory / name).parent.mkdir(parents=True, exist_ok=True)
        (directory / name).write_text(f"tool's {name}\n")
    od.write_marker(directory, files)


def _stage(target, overwrite, files):
    with od.StagedOutput(target, overwrite) as staged:
        for name in files:
            (staged.stage / name).parent.mkdir(parents=True, exist_ok=True)
            (staged.stage / name).write_text(f"new {name}\n")
        staged.commit()
    return staged


def test_overwrite_replaces_only_this_tools_files(tmp_path):
    out = tmp_path / "outputs" / "twin"
    _ours(out, ["metrics.json", "figures/joints.png", "figures/old.png"])
    (out / "notes.txt").write_text("my notes\n")
    (out / "figures" / "mine.png").write_bytes(b"my figure")
    (out / "run-6").mkdir()
    (out / "run-6" / "log.txt").write_text("my run\n")
    mine = {k: v for k, v in snapshot(out).items() if k.startswith(("notes", "run-6"))
            or k == "figures/mine.png"}
    staged = _stage(out, True, ["metrics.json", "figures/joints.png"])
    assert sorted(staged.kept) == ["figures/mine.png", "notes.txt", "run-6/log.txt"]
    after = snapshot(out)
    assert {k: after[k] for k in mine} == mine                 # the user's, unchanged
    assert (out / "metrics.json").read_text() == "new metrics.json\n"
    assert not (out / "figures" / "old.png").exists()          # the tool's old file: gone
    assert "notes.txt" not in od.read_marker(out)["files"]     # still not the tool's
    staged = _stage(out, True, ["metrics.json"])               # and kept again next time
    assert sorted(staged.kept) == ["figures/mine.png", "notes.txt", "run-6/log.txt"]


def test_overwrite_refuses_a_user_file_with_an_outputs_name(tmp_path):
    out = tmp_path / "out"
    _ours(out, ["metrics.json"])
    (out / "replay.html").write_text("my own page\n")
    before = snapshot(out)
    with pytest.raises(od.OutputError, match="your file .*replay.html has the name of an output"):
        _stage(out, True, ["metrics.json", "replay.html"])
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]     # no stage, no lock left


def test_overwrite_refuses_an_output_without_a_file_list(tmp_path, capsys):
    out = tmp_path / "old"
    out.mkdir()
    (out / od.MARKER).write_text(json.dumps({"schema": od.OLD_MARKER_SCHEMA}) + "\n")
    (out / "notes.txt").write_text("mine\n")
    assert_refused(capsys, ["run", "--out", out, "--overwrite", "--duration", "1"], out,
                   "baxter-nash run: error: --out: ")


def test_campaign_overwrite_keeps_the_users_folders(tmp_path):
    from baxter_nash.diagrams.campaign.store import CampaignDirectory, OWNED
    out = tmp_path / "robustness"
    _ours(out, [])
    od.write_marker(out, OWNED, kind="campaign")
    for name in ("results.parquet", "summary.md", "figures/outcomes.png", "campaign.yaml"):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("tool\n")
    (out / "run-6").mkdir()
    (out / "run-6" / "metrics.json").write_text("the user's reproduction\n")
    (out / "figures" / "notes.md").write_text("mine\n")
    with CampaignDirectory(out, "campaign: {}\n", overwrite=True) as d:
        assert sorted(d.kept) == ["figures/notes.md", "run-6/metrics.json"]
    assert (out / "run-6" / "metrics.json").read_text() == "the user's reproduction\n"
    assert (out / "figures" / "notes.md").read_text() == "mine\n"
    assert not (out / "results.parquet").exists() and not (out / "summary.md").exists()


def test_a_campaigns_reproduce_hint_writes_beside_it():
    from baxter_nash.diagrams.campaign.plan import load_campaign
    plan = load_campaign(SCENARIOS / "robustness.yaml")
    assert plan.command(6, "robustness.yaml", "outputs/robustness/").endswith(
        "--run 6 --out outputs/robustness-run-6")


def test_stability_replaces_only_an_earlier_report(tmp_path, capsys):
    thesis = tmp_path / "thesis.tex"
    thesis.write_text("\\documentclass{article}\n")
    assert_refused(capsys, ["stability", "--out", thesis, "--overwrite"], thesis,
                   "baxter-nash stability: error: --out: ")
    report = tmp_path / "old.json"
    report.write_text(json.dumps({"schema": "baxter-nash/stability/1"}))
    od.StagedOutput(report, True, kind="file", schema="baxter-nash/stability")  # accepted


@pytest.mark.parametrize("umask, file_mode, dir_mode", [(0o022, 0o644, 0o755),
                                                     (0o077, 0o600, 0o700),
                                                     (0o002, 0o664, 0o775)])
def test_reports_get_the_file_mode_of_other_outputs(tmp_path, umask, file_mode, dir_mode):
    """The modes open() and mkdir() would give under the umask (not mkstemp's 0600)."""
    old = os.umask(umask)
    try:
        with od.StagedOutput(tmp_path / "r.json", False, kind="file") as staged:
            staged.stage.write_text("{}")
            staged.commit()
        with od.StagedOutput(tmp_path / "d", False) as staged:
            staged.commit()
    finally:
        os.umask(old)
    assert (tmp_path / "r.json").stat().st_mode & 0o777 == file_mode
    assert (tmp_path / "d").stat().st_mode & 0o777 == dir_mode


def test_default_outputs_are_named_after_the_config(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli._config_name("scenarios/baxter_twin.yaml") == "baxter_twin"
    assert cli._config_name(None) == "default"
    assert cli._config_name("outputs/x-excitation/log.csv") == "log"      # identify's
    (tmp_path / "mine.yaml").write_text("duration: 1.0\n")
    code, _, err = run_cli(capsys, "run", "--config", "mine.yaml", "--no-replay")
    assert code == 0 and err == []
    assert sorted(p.name for p in (tmp_path / "outputs").iterdir()) == ["mine"]
    assert (tmp_path / "outputs" / "mine" / "metrics.json").exists()
    assert cli.build_parser().parse_args(["stability"]).out is None
    assert (ROOT / ".gitignore").read_text().splitlines().count("outputs/") == 1


def test_the_setup_installs_only_when_pyproject_changed(tmp_path):
    project = tmp_path / "p"
    (project / "scripts").mkdir(parents=True)
    (project / "scripts" / "setup_venv.sh").write_text(
        (ROOT / "scripts" / "setup_venv.sh").read_text())
    (project / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    bin_ = project / ".venv" / "bin"
    bin_.mkdir(parents=True)
    calls = project / "calls"
    (bin_ / "python").write_text(f"#!/bin/sh\necho \"$@\" >> {calls}\n")
    (bin_ / "baxter-nash").write_text("#!/bin/sh\n")
    for f in bin_.iterdir():
        f.chmod(0o755)
    for _ in range(2):
        subprocess.run(["bash", "scripts/setup_venv.sh", "test"], cwd=project, check=True)
    assert len(calls.read_text().splitlines()) == 1              # once, then nothing
    (project / "pyproject.toml").write_text("[project]\nname = 'y'\n")
    subprocess.run(["bash", "scripts/setup_venv.sh", "test"], cwd=project, check=True)
    assert len(calls.read_text().splitlines()) == 2


# Verdicts -------------------------------------------------------------------------------

def test_a_pick_and_place_cut_short_fails_with_exit_3(tmp_path, capsys):
    out = tmp_path / "short"
    code, stdout, err = run_cli(capsys, "run", "--config", SCENARIOS / "pick_and_place.yaml",
                                "--duration", "3", "--no-replay", "--out", out)
    assert code == cli.EXIT_NOT_FINE
    assert len(err) == 1 and err[0].startswith("baxter-nash run: task_failed: the run ended "
                                               "at 3 s, before the arm left the place"), err
    assert "task: block " in stdout
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"]["status"] == "task_failed"


def _block(**changes):
    block = dict(grasped=True, block_dropped=False, dropped_at_s=None, touched_obstacle=False,
                 obstacle_contact_s=None, distance_to_marker_m=0.002)
    return {**block, **changes}


def test_each_way_a_pick_and_place_fails_is_named():
    from types import SimpleNamespace
    from baxter_nash.diagrams.world.contact import Grasp, task_failures, task_summary
    plan = SimpleNamespace(grasp_end=5.0, release_end=15.0)
    grasp = Grasp()
    assert task_failures(_block(), grasp, plan, 24.0) == []
    dropped = task_failures(_block(block_dropped=True, dropped_at_s=7.25,
                                   distance_to_marker_m=0.50), grasp, plan, 24.0)
    assert [why for _, why in dropped] == ["the block was dropped at 7.250 s",
                                           "the block ended 500.0 mm from the marker "
                                           "(tolerance 10 mm)"]
    hit = task_failures(_block(touched_obstacle=True, obstacle_contact_s=9.0), grasp, plan, 24.0)
    assert hit == [(9.0, "the obstacle was touched at 9.000 s")]
    assert task_failures(_block(grasped=False), grasp, plan, 24.0)[0][1].endswith("(not grasped)")
    assert task_summary(_block(block_dropped=True, dropped_at_s=7.25)) == (
        "block grasped, dropped at 7.250 s, obstacle untouched, ends 2.0 mm from the marker")


def test_rms_is_one_quantity_in_every_table():
    from baxter_nash.diagrams.campaign.run import _metrics_row
    from baxter_nash.diagrams.run.metrics import table_row
    from baxter_nash.diagrams.run.simulate import simulate
    from baxter_nash.diagrams.scenario import Scenario
    from baxter_nash.diagrams.studies import compare
    m = simulate(Scenario(duration=7.0)).metrics
    whole = max(m["tracking_error_rms_rad"].values())
    settled = max(m["tracking_error_rms_after_settling_rad"].values())
    assert whole != pytest.approx(settled, rel=0.1)
    row = compare.row_of("Nash", "ideal", m)
    campaign = _metrics_row(m)
    for table in (row, campaign, table_row(m)):
        assert table["tracking_error_rms_max_rad"] == whole
        assert table["tracking_error_rms_after_settling_max_rad"] == settled
    assert "tracking_error_rms_rad" not in compare.COLUMNS and "rms_error_rad" not in campaign


SMOOTH_TWIN_100HZ = """
controller: !Nash {preset: paper}
hardware:
  control_rate_hz: 100.0
  command_latency_s: 0.02
  gravity_compensation: robot
  gravity_model_error: 0.02
  torque_bandwidth_hz: 20.0
  sensor_rate_hz: 100.0
  velocity_filter_hz: 20.0
  viscous_friction_nms: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
plant: {link_perturbation: 0.05}
plant_config: {time_step: 0.01}
"""


@pytest.fixture(scope="module")
def twin_report():
    from baxter_nash.diagrams.scenario import load_scenario_text
    from baxter_nash.diagrams.stability.report import stability_report
    stages = []
    cfg = load_scenario_text(SMOOTH_TWIN_100HZ)
    return cfg, stability_report(cfg, margins=False, check_delay_s=60.0,
                                 progress=stages.append), stages


def test_the_delay_margin_is_the_simulated_loops(twin_report):
    """The reported margin of the twin's loop, simulated at 0.9x and 1.1x: its motion dies
    out below and grows above (the loop `run` simulates: the task, then 60 s of holding)."""
    _, report, _ = twin_report
    g = report["twin"]["drake"]
    margin = g["largest_stable_command_latency_s"]
    assert 0.3 < margin < 1.0
    assert g["spectral_radius_there"] < 1.0 < g["spectral_radius_one_period_beyond"]
    below, above = g["simulated_check"]
    assert (below["factor"], below["verdict"]) == (0.9, "dies out")
    assert (above["factor"], above["verdict"]) == (1.1, "does not die out")
    assert above["largest_speed_by_span"][-1] > 100 * below["largest_speed_by_span"][-1]


def test_the_lifted_loop_is_drakes_own_at_its_latency(twin_report):
    """x' = F x + G b cut at a one-period hold, lifted to the configured 2-period latency,
    against Drake's Jacobian of the loop built with that latency."""
    from baxter_nash import models
    from baxter_nash.analysis import linearization as lin
    from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
    from baxter_nash.diagrams.stability import sampled as ss
    from baxter_nash.systems import SmoothJointTrajectory
    cfg, report, _ = twin_report
    smooth, _ = ss.smooth_part(cfg)
    loop = build_closed_loop(smooth, trajectory=SmoothJointTrajectory.constant(models.ARM.home),
                             log=False)
    ctx, _ = ss.discrete_equilibrium(loop, loop.diagram.CreateDefaultContext(), models.ARM.home)
    direct = np.max(np.abs(np.linalg.eigvals(lin.discrete_update_jacobian(loop.diagram, ctx))))
    assert report["twin"]["drake"]["spectral_radius"] == pytest.approx(direct, abs=1e-10)


def test_frequency_sweeping_equals_the_exhaustive_delay_search():
    from baxter_nash.analysis import sampled
    from baxter_nash.diagrams.controllers import Nash
    game, sol = Nash(preset="paper").solve(10.0)
    K, B, h = sum(sol.K), game.B[0], 0.01
    exhaustive = sampled.largest_stable_delay(game.A, B, K, h)
    Phi, Gamma = sampled.zoh_discretisation(game.A, B, h)
    swept = sampled.largest_stable_delay_of(Phi, Gamma, -K)
    assert swept[0] == exhaustive[0] == 33
    assert swept[1] == pytest.approx(exhaustive[1], abs=1e-12)
    assert swept[2] == pytest.approx(exhaustive[2], abs=1e-12)


def test_every_verdict_names_its_system(twin_report):
    from baxter_nash.diagrams.stability.report import format_report
    _, report, stages = twin_report
    text = format_report(report)
    for system in ("the ideal arm, exactly modelled, continuous (no hardware effects): at the "
                   "held posture",
                   "The ideal arm with the scenario's plant error",
                   "The twin's loop as run simulates it, linearised by Drake",
                   "The nominal error system sampled at 10 ms"):
        assert system in text
    assert "the branch ends at" not in text
    assert any("linearising the twin" in s for s in stages) and len(stages) >= 4


def test_the_ideal_arm_is_announced_as_such_and_the_optimum_says_what_it_is_of(tmp_path, capsys):
    code, out, err = run_cli(capsys, "run", "--set", "hardware: {}", "--duration", "1",
                             "--no-replay", "--out", tmp_path / "r")
    assert code == 0 and err == []
    assert out.splitlines()[0].startswith("baxter-nash run: Nash on the ideal arm")
    assert "the twin" not in out
    assert "beside the optimum of the regulation problem from e0 (1/2 e0' P_i e0" in out
    ts = np.load(tmp_path / "r" / "timeseries.npz")
    meanings = dict(ts["meanings"])
    assert meanings["q"].startswith("true") and meanings["e"].startswith("the controller's")
    assert set(meanings) | {"meanings"} == set(ts.files) and all(meanings.values())


def test_compare_honours_a_plant_error_and_refuses_a_base_controller(tmp_path, capsys):
    from baxter_nash.diagrams.studies import compare
    f = tmp_path / "cmp.yaml"
    f.write_text("base: {plant: {mass_scale: 1.2}}\ncontrollers: [!Nash {}]\n")
    worlds = compare.worlds_of(compare.load_comparison(f))
    assert [w for w, _ in worlds] == ["ideal", "plant error"]
    assert worlds[1][1].plant.mass_scale == 1.2 and worlds[0][1].plant.mass_scale == 1.0
    f.write_text("base:\n  duration: 8\n  controller: !Nash {}\ncontrollers: [!Nash {}]\n")
    assert_refused(capsys, ["compare", "--config", f, "--out", tmp_path / "o"], tmp_path,
                   "baxter-nash compare: error: base.controller: a comparison runs each")


# One line, never a traceback -------------------------------------------------------------

def test_compare_shorter_than_its_settling_window(tmp_path, capsys):
    f = tmp_path / "cmp.yaml"
    f.write_text("base: {duration: 3}\ncontrollers: [!Nash {}]\n")
    assert_refused(capsys, ["compare", "--config", f, "--out", tmp_path / "o"], tmp_path,
                   "baxter-nash compare: error: base.duration: 3 is invalid; a comparison "
                   "ranks the RMS error after settling (from 5 s)")


@pytest.mark.parametrize("argv, starts", [
    (["run", "--seed", str(2**64)], "baxter-nash run: error: seed: 18446744073709551616 is "
                                    "invalid; give an integer in [0, 18446744073709551615]"),
    (["run", "--out", "/proc/nope"], "baxter-nash run: error: --out: cannot write into /proc"),
    (["solve", "--game", SCENARIOS / "pick_and_place.yaml"],
     "baxter-nash solve: error: --game "),
    (["campaign", SCENARIOS / "robustness.yaml", "--scheduler", "nope"],
     "baxter-nash campaign: error: --scheduler: 'nope' is neither an address nor a file"),
    (["stability", "--check-delay", "-1"],
     "baxter-nash stability: error: --check-delay: -1.0 is not a positive duration"),
])
def test_bad_options_get_one_line(tmp_path, monkeypatch, capsys, argv, starts):
    monkeypatch.chdir(tmp_path)
    assert_refused(capsys, argv, tmp_path, starts)


def test_a_garbage_scheduler_file(tmp_path, capsys):
    f = tmp_path / "scheduler.json"
    f.write_text("not json")
    assert_refused(capsys, ["campaign", SCENARIOS / "robustness.yaml", "--scheduler", f,
                            "--out", tmp_path / "o"], tmp_path,
                   f"baxter-nash campaign: error: --scheduler: {f} is not a Dask scheduler file")


def test_duplicate_yaml_keys_are_refused_with_their_lines(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("duration: 8\nhardware: {}\nduration: 9\n")
    assert_refused(capsys, ["run", "--config", f, "--out", tmp_path / "o"], tmp_path,
                   "baxter-nash run: error: duration: given twice (lines 1 and 3); keep one")


def test_a_stiff_damping_names_its_field(tmp_path, capsys):
    line = assert_refused(capsys, ["run", "--set", "plant: {damping_scale: 30}", "--duration",
                                   "1", "--no-replay", "--out", tmp_path / "o"], tmp_path,
                          "baxter-nash run: error: the simulation failed at t = ")
    assert "the likely field: plant.damping_scale (30" in line


def test_a_closed_pipe_ends_quietly():
    p = subprocess.Popen([BAXTER_NASH, "schema"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    _, err = p.communicate(timeout=120)
    assert p.returncode == cli.EXIT_BROKEN_PIPE and err == b""


TINY_CAMPAIGN = """
base: {duration: 30.0, trajectory_duration: 20.0}
controllers: [!Nash {}]
vary:
  - {field: plant.mass_scale, distribution: !Uniform {low: 0.9, high: 1.1}}
samples: 40
seed: 1
"""


@pytest.mark.wallclock
def test_ctrl_c_on_a_campaign_prints_one_line(tmp_path):
    """Also beside another Dask cluster: port 8787 (Dask's default) held by another
    process costs no warning line."""
    import socket
    f = tmp_path / "c.yaml"
    f.write_text(TINY_CAMPAIGN)
    out = tmp_path / "o"
    other = socket.socket()
    try:
        other.bind(("127.0.0.1", 8787))
        other.listen()
    except OSError:
        pass                                       # already held: the same situation
    p = subprocess.Popen([BAXTER_NASH, "campaign", f, "--out", out, "--workers", "2"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True, preexec_fn=sigint_default)
    for line in p.stdout:                     # the cluster is up and running
        if " on 2 local workers" in line:
            break
    time.sleep(8.0)
    os.killpg(p.pid, signal.SIGINT)           # as a terminal's Ctrl-C: the whole group
    _, err = p.communicate(timeout=120)
    other.close()
    lines = [line for line in err.splitlines() if line.strip()]
    assert p.returncode == cli.EXIT_INTERRUPTED
    assert len(lines) == 1 and lines[0].startswith("baxter-nash campaign: interrupted (SIGINT)")


def test_an_interrupt_before_any_run_names_no_directory(tmp_path, capsys):
    from types import SimpleNamespace
    code = cli._campaign_interrupted(KeyboardInterrupt(), SimpleNamespace(size=5),
                                     str(tmp_path / "never"))
    err = capsys.readouterr().err.strip()
    assert code == cli.EXIT_INTERRUPTED
    assert err == ("baxter-nash campaign: interrupted (SIGINT); no run had finished; nothing "
                   "was written")


def test_counted_words_agree():
    assert cli._count(1, "controller") == "1 controller"
    assert cli._count(2, "run") == "2 runs"


# Outputs --------------------------------------------------------------------------------

def test_saved_yaml_keeps_every_tag():
    from baxter_nash.diagrams.campaign.plan import dump_campaign, load_campaign
    from baxter_nash.diagrams.scenario import Scenario, dump_scenario, load_scenario_text
    text = dump_scenario(Scenario())
    assert "controller: !Nash" in text and "world: !Welded" in text
    assert load_scenario_text(text).as_dict() == Scenario().as_dict()
    campaign = dump_campaign(load_campaign(SCENARIOS / "robustness.yaml").campaign)
    assert "!Uniform" in campaign and "!NashIntegral" in campaign


def test_a_runs_scenario_record_is_what_drakes_yaml_load_reads(tmp_path):
    """metrics.json's `config` (Scenario.as_dict) parses the scenario's YAML with libyaml
    (yaml_schema.load_data); Drake's yaml_load(data=...) is the reference: the same data,
    tags as `_tag`, for every controller in either world, on the twin, for each scenario
    file, and with a private root key (an anchor) dropped."""
    import dataclasses
    from pydrake.common.yaml import yaml_load
    from baxter_nash.diagrams.config.yaml_schema import dump_typed, load_data
    from baxter_nash.diagrams.controllers import CONTROLLERS
    from baxter_nash.diagrams.scenario import Scenario, load_scenario
    from baxter_nash.diagrams.world import WORLDS
    twin = load_scenario(SCENARIOS / "baxter_twin.yaml")
    scenarios = [dataclasses.replace(base, controller=c(), world=w())
                 for base in (Scenario(), twin) for c in CONTROLLERS for w in WORLDS]
    scenarios += [load_scenario(SCENARIOS / f) for f in ("pick_and_place.yaml",
                                                          "paper_experiment_twin.yaml")]
    for scenario in scenarios:
        text = dump_typed(scenario)
        assert load_data(text) == yaml_load(data=text) == scenario.as_dict()
    text = "_speed: &v 0.5\nduration: *v\ncontroller: !Nash {preset: paper}\n"
    assert load_data(text) == yaml_load(data=text) == {
        "duration": 0.5, "controller": {"_tag": "!Nash", "preset": "paper"}}


def test_the_recorded_versions_are_read_once_and_handed_out_apart(monkeypatch):
    """After the first call the distributions' metadata is not read again (a reading
    would raise here), and each call hands out its own dict."""
    import importlib.metadata
    from baxter_nash.diagrams.run.metrics import versions
    a = versions()
    def unread(name):
        raise AssertionError(f"read {name} again")
    monkeypatch.setattr(importlib.metadata, "version", unread)
    b = versions()
    assert a == b and a is not b and a["drake"] and a["numpy"] == np.__version__


def test_schema_lists_every_field(capsys):
    import dataclasses
    from baxter_nash.diagrams.scenario import Scenario, load_scenario_text
    code, out, err = run_cli(capsys, "schema")
    assert code == 0 and err == []
    assert load_scenario_text(out).as_dict() == Scenario().as_dict()

    def names(obj, prefix=""):
        for f in dataclasses.fields(obj):
            yield f.name
            value = getattr(obj, f.name)
            if dataclasses.is_dataclass(value):
                yield from names(value)
    for name in names(Scenario()):
        assert f"{name}:" in out, name
    for tag in ("!Nash", "!NashIntegral", "!TeamLQR", "!InverseDynamicsPD", "!PDGravity",
                "!Welded", "!Contact"):
        assert tag in out


def test_coincident_eigenvalues_are_counted():
    from baxter_nash.diagrams.run.figures import coincident
    w = np.array([-1 + 2j, -1 - 2j, -1 + 2j, -3.0, -1 + 2j * (1 + 1e-12)])
    found = {complex(round(z.real, 6), round(z.imag, 6)): c for z, c in coincident(w)}
    assert found == {-1 + 2j: 3}


def test_ecdfs_start_at_zero_and_legends_cover_no_curve(tmp_path):
    from baxter_nash.diagrams.campaign.summary import _ecdf
    from baxter_nash.diagrams.run.figures import _joint_panels, joint_legend
    fig, ax = plt.subplots()
    _ecdf(ax, np.array([3.0, 1.0, 2.0]), "x")
    y = ax.lines[0].get_ydata()
    assert y[0] == 0.0 and y[-1] == 1.0
    plt.close(fig)
    fig, axes = _joint_panels("t", "y", models.BAXTER.short_names)
    for a in axes:
        a.plot([0, 1], [0, 1], label="run")
    joint_legend(fig, axes)
    assert all(a.get_legend() is None for a in axes)
    assert fig.axes[len(axes)].get_legend() is not None
    plt.close(fig)


def test_info_gives_units(capsys):
    code, out, _ = run_cli(capsys, "info")
    assert code == 0
    assert "[rad]" in out and "[rad/s]" in out and "[N m]" in out and "[N m s]" in out


def test_every_run_status_has_a_place_in_the_campaign_summary():
    """A contact campaign's task_failed runs (issue 21's map) are ranked and counted."""
    from baxter_nash.diagrams.campaign.run import STATUS
    from baxter_nash.diagrams.campaign.summary import OUTCOMES, worst_runs
    rows = [dict(status=s, final_error_max_rad=0.1) for s in list(STATUS.values()) + ["error"]]
    assert [r["status"] for r in worst_runs(rows)] == ["error", "unstable", "limits",
                                                      "task_failed", "ok"]
    assert set(STATUS.values()) | {"error"} == set(OUTCOMES)
