"""What scripts/bench_campaign.py measures: a campaign's throughput with 1 and 2 local
workers, the parallel efficiency, and the per-run overhead against bare `simulate` calls
of the same scenarios in one process, split into the part outside the runs (dispatch,
the campaign's start and end) and the runs' own time in the worker; beside them, the
machine's own two-core scaling (two processes of bare runs at once against one alone),
the bound under which the campaign's parallel efficiency is measured."""

import concurrent.futures
import multiprocessing
import statistics
import tempfile
import time
import warnings
from pathlib import Path

from baxter_nash.diagrams.campaign.plan import load_campaign
from baxter_nash.diagrams.campaign.run import dask_client, run_campaign

CAMPAIGN = """\
base:
  controller: !Nash {{preset: default}}
  duration: {duration}
samples: {runs}
seed: 1
vary:
  - field: plant.mass_scale
    distribution: !Uniform {{low: 0.95, high: 1.05}}
"""


def _plan(runs, duration, directory):
    path = Path(directory) / "bench.yaml"
    path.write_text(CAMPAIGN.format(runs=runs, duration=duration))
    return load_campaign(path)


def _simulate(scenario):
    """`simulate`, without the warning every run of an indefinite-weight game repeats."""
    from baxter_nash.analysis import IndefiniteWeightWarning
    from baxter_nash.diagrams.run.simulate import simulate
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IndefiniteWeightWarning)
        return simulate(scenario)


def _seconds_per_simulate(scenarios):
    """Mean wall time of `simulate` over the scenarios, on one BLAS thread as a campaign
    worker runs them (campaign.run.execute), so that the two are timed alike."""
    from baxter_nash.analysis.threads import one_blas_thread
    with one_blas_thread():
        start = time.perf_counter()
        for scenario in scenarios:
            _simulate(scenario)
        return (time.perf_counter() - start) / len(scenarios)


def bare_seconds_per_run(plan):
    """Mean wall time of `simulate` over the campaign's scenarios, in this process."""
    return _seconds_per_simulate([run.scenario for run in plan.runs()])


def bare_batch_s_per_run(texts):
    """The same over scenarios given as YAML text (a pool task)."""
    from baxter_nash.diagrams.scenario import load_scenario_text
    return _seconds_per_simulate([load_scenario_text(text, "benchmark run") for text in texts])


def machine_parallel_efficiency(pool, texts):
    """One pool process of bare runs alone, then two at once (one each): the time per run
    alone over the mean of the two, 1 where the two cores do not slow each other."""
    alone = pool.submit(bare_batch_s_per_run, texts).result()
    both = [pool.submit(bare_batch_s_per_run, texts) for _ in range(2)]
    return alone / statistics.mean(f.result() for f in both)


def _bare_pool(texts):
    """Two spawned processes, each warmed by a run (imports, first build)."""
    pool = concurrent.futures.ProcessPoolExecutor(
        2, mp_context=multiprocessing.get_context("spawn"))
    for f in [pool.submit(bare_batch_s_per_run, texts[:1]) for _ in range(2)]:
        f.result()
    return pool


def _campaign_on_new_cluster(plan, workers, out):
    """(cluster start s, campaign s, mean s a run took inside its worker): a campaign on
    a LocalCluster started for it (its start, and its workers' imports and warm run,
    timed apart); the in-run time is each row's own `wall_time_s` (campaign.run.run_row)."""
    start = time.perf_counter()
    with dask_client(workers) as client:
        started = time.perf_counter()
        result = run_campaign(plan, out, client=client)
        wall = time.perf_counter() - started
    return started - start, wall, statistics.mean(row["wall_time_s"] for row in result.rows)


def bench_campaign(runs=32, duration=4.0, rounds=5):
    """A campaign of `runs` runs on one and on two local workers against the same runs
    as bare `simulate` calls in this process. This machine's speed drifts by up to 2x
    within minutes, so each campaign is bracketed by bare runs, just before and just
    after it, and compared with their mean: per round, bare, one worker, bare, two
    workers, bare. Each campaign runs on a cluster started for it and closed after it
    (its start timed apart), so that no idle cluster shares the bare runs' process.
    Per round: the per-run overhead of one worker against its bracket, and the parallel
    efficiency of two workers against one, each against its own bracket (the machine's
    speed at that moment); the figures are the medians over `rounds` rounds. After each
    round, the machine's own scaling (`machine_parallel_efficiency`) on the same runs,
    in two processes that are not the campaign's."""
    from baxter_nash.diagrams.scenario import dump_scenario
    out = {"runs": runs, "duration_s": duration, "rounds": rounds}
    with tempfile.TemporaryDirectory() as tmp:
        plan = _plan(runs, duration, tmp)
        _simulate(plan.runs()[0].scenario)             # warm: imports, plan, caches
        texts = [dump_scenario(run.scenario) for run in plan.runs()]
        with _bare_pool(texts) as pool:
            rows, starts = _rounds(plan, rounds, tmp, pool, texts)
    out["by_round"] = rows
    for key in rows[0]:
        out[key] = statistics.median(row[key] for row in rows)
    out["workers"] = {w: {"cluster_start_s": statistics.median(starts[w]),
                          "runs_per_s": 1.0 / out[k]}
                      for w, k in ((1, "one_worker_s_per_run"), (2, "two_workers_s_per_run"))}
    return out


def _rounds(plan, rounds, tmp, pool, texts):
    """Each round's figures (`_round`), with the machine's scaling measured after it, and
    each cluster's start time by worker count."""
    rows, starts, runs = [], {1: [], 2: []}, len(texts)
    for r in range(rounds):
        bare, per_run, in_run = [bare_seconds_per_run(plan)], {}, {}
        for w in (1, 2):
            start_s, wall, in_run[w] = _campaign_on_new_cluster(plan, w,
                                                                Path(tmp) / f"w{w}r{r}")
            starts[w].append(start_s)
            per_run[w] = wall / runs
            bare.append(bare_seconds_per_run(plan))
        row = _round(bare, per_run, in_run[1])
        row["machine_parallel_efficiency"] = machine_parallel_efficiency(pool, texts)
        rows.append(row)
    return rows, starts


def _round(bare, per_run, in_run_one):
    """One round's figures from its three bare measurements (before one worker, between,
    after two workers), the two campaigns' wall time per run and the mean time a run
    took inside the one worker. The one worker's overhead is split in two: outside the
    runs (dispatch, the campaign's start and end: its wall time per run less the mean
    in-run time) and inside them (the in-run time against the bare runs')."""
    one_ref, two_ref = (bare[0] + bare[1]) / 2, (bare[1] + bare[2]) / 2
    one, two = per_run[1] / one_ref, per_run[2] / two_ref     # in bare runs' time
    outside = per_run[1] - in_run_one
    return {"bare_simulate_s_per_run": statistics.mean(bare),
            "bare_spread": max(bare) / min(bare) - 1.0,
            "one_worker_s_per_run": per_run[1], "two_workers_s_per_run": per_run[2],
            "overhead_s_per_run": per_run[1] - one_ref,
            "overhead_fraction_of_bare_run": one - 1.0,
            "outside_runs_s_per_run": outside,
            "outside_runs_fraction_of_bare_run": outside / one_ref,
            "in_run_over_bare_run": in_run_one / one_ref,
            "parallel_efficiency": one / (2.0 * two)}
