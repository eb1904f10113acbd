"""Campaigns on Dask: the same table from one worker, two workers, an external cluster, a
killed worker and a killed-then-resumed campaign; failing runs recorded, bad files refused."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from baxter_nash.diagrams import cli
from baxter_nash.diagrams.campaign.plan import load_campaign
from baxter_nash.diagrams.campaign.run import run_campaign
from baxter_nash.diagrams.campaign.store import TIMING, read_results
from baxter_nash.diagrams.scenario import dump_scenario
from baxter_nash.diagrams.config.yaml_schema import ConfigError

BIN = Path(sys.executable).parent

CAMPAIGN = """\
base:
  controller: !Nash {preset: default}
  duration: 2.0
  log_period: 0.02
controllers:
  - !Nash {preset: default}
  - !InverseDynamicsPD {matched: {preset: default}}
samples: 4
seed: 11
vary:
  - field: plant.mass_scale
    distribution: !Uniform {low: 0.9, high: 1.1}
  - field: plant.payload_kg
    values: [0.0, 0.5]
"""
RUNS = 16


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("campaign") / "c16.yaml"
    path.write_text(CAMPAIGN)
    return path


def comparable(rows):
    """The rows by index without the timing columns (the only ones that may differ)."""
    return {r["index"]: {k: v for k, v in r.items() if k not in TIMING} for r in rows}


@pytest.fixture(scope="module")
def one_worker(campaign_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("one") / "out"
    result = run_campaign(load_campaign(campaign_file), out, workers=1)
    return comparable(result.rows)


def assert_same_table(rows, reference):
    indices = [r["index"] for r in rows]
    assert sorted(indices) == list(range(RUNS)), indices
    table = comparable(rows)
    assert table.keys() == reference.keys()
    for k in reference:
        assert table[k] == reference[k], k


def test_campaign_expands_deterministically(campaign_file):
    plan = load_campaign(campaign_file)
    assert plan.size == RUNS and plan.labels == ["Nash (default)", "InverseDynamicsPD (matched)"]
    a, b = plan.run(5), load_campaign(campaign_file).run(5)
    assert a.values == b.values and dump_scenario(a.scenario) == dump_scenario(b.scenario)
    # common random numbers: run 4 and 5 differ only in the controller
    c = plan.run(4)
    assert c.values == a.values and c.controller != a.controller
    # sample s draws from the generator seeded (seed, s), whatever the grid point
    rng = np.random.default_rng([11, plan.run(13).sample])
    assert plan.run(13).values["plant.mass_scale"] == pytest.approx(rng.uniform(0.9, 1.1), abs=0)


@pytest.mark.parametrize("duration", [0.5, 2.0, 3.0, 7.9, 8.0, 24.0])
@pytest.mark.parametrize("threads", [1, 2, 3, 4])
def test_short_runs_go_several_to_a_task_shared_evenly(duration, threads):
    """Every run once, in order; up to 8 s of simulation a task; at least two tasks a
    thread and a multiple of the threads (or one run a task); sizes within one run."""
    from baxter_nash.diagrams.campaign.tasks import group
    for n in range(1, 61):
        groups = group(list(range(n)), [duration] * n, threads)
        sizes = [len(g) for g in groups]
        assert [i for g in groups for i in g] == list(range(n))
        assert max(sizes) * duration <= 8.0 or max(sizes) == 1
        assert max(sizes) - min(sizes) <= 1
        assert len(groups) == n or (len(groups) % threads == 0 and len(groups) >= 2 * threads)
    # by hand: sixteen 2 s runs make four tasks of four runs on one or two threads
    assert [len(g) for g in group(list(range(16)), [2.0] * 16, 2)] == [4, 4, 4, 4]
    assert [len(g) for g in group(list(range(18)), [2.0] * 18, 2)] == [3] * 6
    assert group(list(range(5)), [24.0] * 5, 2) == [[k] for k in range(5)]


def test_a_scheduler_without_workers_yet_groups_for_one_thread():
    """An external scheduler's workers may join after the campaign is submitted."""
    from baxter_nash.diagrams.campaign.run import worker_threads
    def client(workers):
        return type("Client", (), {"scheduler_info": lambda self: {"workers": workers}})()
    assert worker_threads(client({"tcp://a": {"nthreads": 2}, "tcp://b": {"nthreads": 3}})) == 5
    assert worker_threads(client({})) == 1


def test_two_workers_give_the_one_worker_table(campaign_file, one_worker, tmp_path):
    result = run_campaign(load_campaign(campaign_file), tmp_path / "out", workers=2)
    assert result.workers == 2 and result.ran == RUNS
    assert result.tasks == 4                  # sixteen 2 s runs, four to a task
    assert_same_table(result.rows, one_worker)
    assert all(r["status"] in ("ok", "limits", "unstable") for r in result.rows)
    labels = load_campaign(campaign_file).labels
    assert [r["controller"] for r in sorted(result.rows, key=lambda r: r["index"])] == \
        [labels[k % 2] for k in range(RUNS)]
    assert (tmp_path / "out" / "results.parquet").exists()
    assert not (tmp_path / "out" / ".parts").exists()


@pytest.mark.wallclock
def test_a_killed_worker_is_replaced_and_its_runs_redone(campaign_file, one_worker, tmp_path):
    from dask.distributed import Client, LocalCluster
    killed = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=50) as cluster, \
            Client(cluster) as client:
        def kill_one(row):
            if not killed:
                busy = [w for w, tasks in client.processing().items() if tasks]
                pid = client.run(os.getpid, workers=busy[:1])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
        result = run_campaign(load_campaign(campaign_file), tmp_path / "out", client=client,
                              on_row=kill_one)
    assert killed
    assert_same_table(result.rows, one_worker)
    assert_same_table(read_results(tmp_path / "out"), one_worker)


def _campaign_process(campaign_file, out, *extra):
    return subprocess.Popen([str(BIN / "baxter-nash"), "campaign", str(campaign_file), "--out",
                             str(out), "--workers", "2", *extra], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _finished_runs(out):
    try:
        return len(read_results(out))
    except Exception:
        return 0


@pytest.mark.wallclock
def test_a_killed_campaign_resumes_to_the_same_table(campaign_file, one_worker, tmp_path):
    out = tmp_path / "out"
    proc = _campaign_process(campaign_file, out)
    deadline = time.monotonic() + 120
    while _finished_runs(out) < 4 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    saved = _finished_runs(out)
    assert 4 <= saved < RUNS, saved
    resumed = run_campaign(load_campaign(campaign_file), out, resume=True, workers=2)
    assert resumed.ran == RUNS - saved
    assert_same_table(resumed.rows, one_worker)


def test_a_run_that_raises_is_recorded_not_fatal(campaign_file, tmp_path, monkeypatch):
    from dask.distributed import Client, LocalCluster
    import importlib
    simulate_module = importlib.import_module("baxter_nash.diagrams.run.simulate")
    real = simulate_module.simulate

    def fragile(scenario, **kw):
        if scenario.plant.payload_kg > 0 and scenario.controller.__class__.__name__ == "Nash":
            raise RuntimeError("the integrator gave up")
        return real(scenario, **kw)
    monkeypatch.setattr(simulate_module, "simulate", fragile)
    with LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        rows = run_campaign(load_campaign(campaign_file), tmp_path / "out", client=client).rows
    errors = [r for r in rows if r["status"] == "error"]
    assert len(rows) == RUNS and len(errors) == 4
    assert all(r["error"] == "RuntimeError: the integrator gave up" for r in errors)
    assert all(r["status"] != "error" for r in rows if r["plant.payload_kg"] == 0)


def test_an_external_dask_cluster_runs_the_same_campaign(campaign_file, one_worker, tmp_path):
    file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--scheduler-file", str(file),
                               "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        procs.append(subprocess.Popen(
            [str(BIN / "dask"), "worker", "--scheduler-file", str(file), "--nworkers", "2",
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from dask.distributed import Client
        with Client(scheduler_file=str(file), timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        code = cli.main(["campaign", str(campaign_file), "--out", str(tmp_path / "out"),
                         "--scheduler", str(file)])
        assert code == 0
        assert_same_table(read_results(tmp_path / "out"), one_worker)
        assert (tmp_path / "out" / "summary.md").exists()
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_one_run_reproduced_alone(campaign_file, one_worker, tmp_path, capsys):
    import json
    code = cli.main(["campaign", str(campaign_file), "--run", "5", "--out", str(tmp_path / "r"),
                     "--no-replay"])
    capsys.readouterr()
    assert code == 0
    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert m["final_error_max_rad"] == one_worker[5]["final_error_max_rad"]
    assert m["config"]["plant"]["mass_scale"] == one_worker[5]["plant.mass_scale"]


BAD = {
    "unknown key": ("vary:\n  - {field: plant.mass_scale, values: [1.0], step: 2}\n",
                    "vary[0].step: unknown field"),
    "unknown top key": ("sample: 3\n", "sample: unknown field"),
    "empty grid": ("vary:\n  - {field: plant.mass_scale, grid: {start: 1, stop: 2, num: 0}}\n",
                   "vary[0].grid.num: 0 is an empty grid"),
    "empty list": ("vary:\n  - {field: plant.mass_scale, values: []}\n",
                   "vary[0].values: the list is empty"),
    "uniform": ("vary:\n  - {field: plant.mass_scale, distribution: !Uniform {low: 2, high: 1}}\n",
                "vary[0].distribution: !Uniform low 2 must be below high 1"),
    "normal": ("vary:\n  - {field: plant.mass_scale, distribution: !Normal {mean: 1, std: 0}}\n",
               "vary[0].distribution: !Normal std 0 must be positive"),
    "log-uniform": ("vary:\n  - {field: plant.mass_scale, distribution: !LogUniform {low: 0, "
                    "high: 1}}\n", "vary[0].distribution: !LogUniform needs 0 < low < high"),
    "unknown distribution": ("vary:\n  - {field: plant.mass_scale, distribution: !Beta {}}\n",
                             "vary[0].distribution: unknown type !Beta"),
    "missing field": ("vary:\n  - {field: plant.mass_scal, values: [1.0]}\n",
                      "vary[0].field: plant.mass_scal: ArmDeviation has no field 'mass_scal'"),
    "no weights": ("vary:\n  - {field: controller.weights.r11, values: [2.0]}\n",
                   "vary[0].field: controller.weights.r11: the field holding 'r11' is empty"),
    "latency without a rate": ("vary:\n  - {field: hardware.command_latency_s, values: [0.001]}\n",
                               "hardware.command_latency_s: 0.001 is invalid; a latency needs a "
                               "sampled controller"),
    "not a number": ("vary:\n  - {field: hardware.gravity_model, values: [1.0]}\n",
                     "vary[0].field: hardware.gravity_model is a str, not a number"),
    "two ways": ("vary:\n  - {field: plant.mass_scale, values: [1.0], grid: {num: 2}}\n",
                 "vary[0]: give exactly one of values, grid or distribution"),
    "draw out of range": ("samples: 50\nvary:\n  - {field: plant.mass_scale, distribution: "
                          "!Normal {mean: 1, std: 5}}\n", "plant.mass_scale"),
    "identical samples": ("samples: 3\nreseed: false\n", "samples: 3 samples of a campaign"),
    "base missing": ("base: nowhere.yaml\n", "base: scenario file not found"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_campaign_files_are_refused_before_any_run(case, tmp_path, capsys):
    text, message = BAD[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=None) as info:
        load_campaign(path)
    assert message in str(info.value), str(info.value)
    before = sorted(tmp_path.iterdir())
    code = cli.main(["campaign", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err, err
    assert sorted(tmp_path.iterdir()) == before
