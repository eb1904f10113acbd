"""What scripts/bench_campaign.py measures: a campaign's throughput with 1 and 2 local
workers, the parallel efficiency, and the per-run overhead against bare `simulate` calls
of the same scenarios in one process, split into the part outside the runs (dispatch,
the campaign's start and end, each timed in the campaign's own window) and the runs' own
time in the worker (against brackets of bare runs, and run by run in pairs, which takes
the machine's drift out); beside them, the machine's own two-core scaling (two processes
of bare runs at once against one alone), the bound under which the campaign's parallel
efficiency is measured; and Dask's own cost for a reference task of a bare run's length
(dask_reference), beside which the project's part of the overhead shows."""

import concurrent.futures
import multiprocessing
import resource
import statistics
import tempfile
import time
import warnings
from pathlib import Path

from baxter_nash.diagrams.campaign.plan import load_campaign
from baxter_nash.diagrams.campaign.run import dask_client, run_campaign, task_arguments
from baxter_nash.diagrams.campaign.tasks import group
from baxter_nash.diagrams.studies.dask_reference import dask_reference
from baxter_nash.diagrams.studies.pairs import (in_turn, paired_efficiency_on_two_workers,
                                              paired_figures, paired_overhead_on_one_worker,
                                              require_pairs)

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
    """A campaign on a LocalCluster started for it (its start, and its workers' imports
    and warm run, timed apart): {cluster_start_s, wall_s, in_run_s (mean), and the
    campaign's own timeline (`timeline`)}. The in-run time is each row's own
    `wall_time_s` (campaign.run.run_row); the rows' arrival times are taken as they
    are written (`on_row`), and folded into their tasks' (`task_arrivals`)."""
    arrivals = []
    start = time.perf_counter()
    with dask_client(workers) as client:
        started, cpu = time.perf_counter(), _process_cpu_s()
        result = run_campaign(plan, out, client=client,
                              on_row=lambda row: arrivals.append(
                                  (time.perf_counter() - started, row["index"],
                                   row["wall_time_s"])))
        wall, cpu = time.perf_counter() - started, _process_cpu_s() - cpu
    return {"cluster_start_s": started - start, "wall_s": wall,
            "s_per_run": wall / len(result.rows), "client_cpu_s_per_run": cpu / len(result.rows),
            "in_run_s": statistics.mean(row["wall_time_s"] for row in result.rows),
            **timeline(task_arrivals(arrivals, plan, workers), wall, one_worker=workers == 1)}


def _process_cpu_s():
    """This process's CPU time, all its threads (the client's and a LocalCluster's
    scheduler's: the CPU two workers on two cores must give up)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def task_arrivals(arrivals, plan, threads):
    """[(a task's arrival time, its runs' time)] in order of arrival, from the rows'
    [(arrival time, index, own run time)]: the runs grouped as the campaign grouped them
    for `threads` worker threads (campaign.tasks.group), a task's arrival its first row's."""
    runs = plan.runs()
    task_of = {run.index: k for k, g in enumerate(group(
        runs, [run.scenario.duration for run in runs], threads)) for run in g}
    tasks = {}
    for t, index, in_run in arrivals:
        first, total = tasks.get(task_of[index], (t, 0.0))
        tasks[task_of[index]] = (first, total + in_run)
    return sorted(tasks.values())


def timeline(arrivals, wall, one_worker):
    """Where a campaign's time outside its runs goes, from its tasks' arrival times (s
    from the campaign's start) and their runs' own times (`task_arrivals`), in the
    campaign's own window (so the machine's drift between campaigns does not enter):
    before the first run started (the directory, the plans, the submission, the worker's
    first parse, plus the first task's return), after the last row arrived (the table's
    merge and the session), and, on one worker, the median gap between one task's
    arrival and the start of the next task's first run (the dispatch a task)."""
    t, in_run = zip(*arrivals)
    out = {"before_first_run_s": t[0] - in_run[0], "after_last_row_s": wall - t[-1]}
    if one_worker and len(t) > 1:
        out["between_tasks_s"] = statistics.median(
            t[k + 1] - t[k] - in_run[k + 1] for k in range(len(t) - 1))
    return out


def _on_workers(client, args, workers):
    """One run on each of `workers` at once; the runs' own times."""
    from baxter_nash.diagrams.campaign.run import execute
    futures = [client.submit(execute, *args, workers=[w], pure=False) for w in workers]
    return [f.result()["wall_time_s"] for f in futures]


def paired_in_run_over_bare_run(plan, passes=2):
    """A run's time inside a campaign worker against the same run in this process, with
    the drift of this machine's speed (up to 1.5x within a minute) taken out: run by
    run, alternately here and on the worker of a one-worker cluster (one task at a
    time, as `execute` runs a campaign's run), each pair back to back and its order
    swapped every pair (`paired_figures`)."""
    ratios = []
    with dask_client(1) as client:
        worker = list(client.scheduler_info()["workers"])
        for k, (run, args) in enumerate(task_arguments(plan, plan.runs()) * passes):
            here, there = in_turn(k, lambda: _seconds_per_simulate([run.scenario]),
                                  lambda: _on_workers(client, args, worker)[0])
            ratios.append(there / here)
    return paired_figures(ratios)


def paired_two_at_once_over_alone(plan, passes=1):
    """The machine's two-core scaling as a campaign's two workers meet it, with the drift
    taken out: run by run on a two-worker cluster, the run alone on one worker, then on
    both at once (order swapped every pair); the ratio is the mean time of the two at
    once over the one alone (`paired_figures`; 1 where the cores do not slow each
    other)."""
    ratios = []
    with dask_client(2) as client:
        workers = sorted(client.scheduler_info()["workers"])
        for k, (_, args) in enumerate(task_arguments(plan, plan.runs()) * passes):
            one, at_once = in_turn(k, lambda: _on_workers(client, args, workers[:1])[0],
                                   lambda: statistics.mean(_on_workers(client, args, workers)))
            ratios.append(at_once / one)
    return paired_figures(ratios)


def bench_campaign(runs=32, duration=4.0, rounds=5, reference_pairs=4, pairs=4):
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
    in two processes that are not the campaign's. After the rounds, the same figures
    with the drift taken out, from `pairs` pairs each of campaigns against bare runs and
    of one worker against two (`drift_free`), and Dask's own cost for a reference task of
    the bare run's length (`dask_reference`, `reference_pairs` pairs; 0 skips it)."""
    require_arguments(runs, duration, pairs, reference_pairs)
    from baxter_nash.diagrams.scenario import dump_scenario
    out = {"runs": runs, "duration_s": duration, "rounds": rounds, "pairs": pairs}
    with tempfile.TemporaryDirectory() as tmp:
        plan = _plan(runs, duration, tmp)
        _simulate(plan.runs()[0].scenario)             # warm: imports, plan, caches
        texts = [dump_scenario(run.scenario) for run in plan.runs()]
        with _bare_pool(texts) as pool:
            rows, starts = _rounds(plan, rounds, tmp, pool, texts)
        inside = paired_in_run_over_bare_run(plan)
        cores = paired_two_at_once_over_alone(plan)
        overhead = paired_overhead(plan, tmp, pairs)
        efficiency = paired_parallel_efficiency(plan, tmp, pairs)
    out["by_round"] = rows
    for key in rows[0]:
        out[key] = statistics.median(row[key] for row in rows)
    reference = (dask_reference(out["bare_simulate_s_per_run"], _row_width(plan), runs,
                                reference_pairs) if reference_pairs else None)
    out.update(drift_free(out, inside, cores, overhead, efficiency, reference))
    out["workers"] = {w: {"cluster_start_s": statistics.median(starts[w]),
                          "runs_per_s": 1.0 / out[k]}
                      for w, k in ((1, "one_worker_s_per_run"), (2, "two_workers_s_per_run"))}
    return out


def _row_width(plan):
    """How many numbers a run's row carries back from its worker (campaign.run.run_row)."""
    from baxter_nash.diagrams.campaign.run import run_row
    return len(run_row(plan.runs()[0].scenario))


def drift_free(medians, inside, cores, overhead, efficiency, reference=None):
    """The campaign's overhead and parallel efficiency with the machine's drift taken
    out: each from pairs of campaigns and bare runs on one cluster (`paired_overhead`,
    `paired_parallel_efficiency`). Beside them, the overhead from its parts: the one
    worker's time a run over its runs' own time (in its campaign's window) times the
    paired ratio of a worker's run, one task at a time, to this process's
    (`paired_in_run_over_bare_run`), which leaves out what the client's and scheduler's
    CPU beside the run costs it; and the machine's two-core scaling in pairs
    (`paired_two_at_once_over_alone`). `medians`: the rounds' medians (`_round`).
    With Dask's cost for a reference task (`dask_reference`), also how far the campaign's
    paired figures lie from it (the differences of the medians; below 0 the campaign
    does better)."""
    beside = {} if reference is None else {
        "dask_reference": reference,
        "overhead_fraction_of_bare_run_dask_reference": reference["overhead"]["median"],
        "parallel_efficiency_dask_reference": reference["efficiency"]["median"],
        "overhead_over_dask_reference": overhead["median"] - reference["overhead"]["median"],
        "efficiency_under_dask_reference":
            reference["efficiency"]["median"] - efficiency["median"]}
    return {**beside,
            "paired_in_run_over_bare_run": inside, "paired_two_at_once_over_alone": cores,
            "paired_overhead": overhead, "paired_parallel_efficiency": efficiency,
            "overhead_fraction_from_parts":
                medians["one_worker_over_its_runs"] * inside["median"] - 1.0,
            "overhead_fraction_of_bare_run_paired": overhead["median"],
            "parallel_efficiency_paired": efficiency["median"]}


def paired_overhead(plan, tmp, pairs=4):
    """The per-run overhead with the drift taken out: on one one-worker cluster, the
    plan's runs as bare `simulate` calls here and as a campaign in turn
    (`pairs.paired_overhead_on_one_worker`: bare, campaign, campaign, bare and then the
    reverse).
    Everything a campaign costs is in it but the cluster's start; the idle cluster sits
    beside the bare runs. Beside it, `in_campaign_run_over_bare_run`: the campaigns'
    runs' own time (their rows' `wall_time_s`) over the bare runs', pair by pair, so the
    overhead splits into the runs' and the rest."""
    runs = len(plan.runs())

    def campaign(client, name):
        start = time.perf_counter()
        result = run_campaign(plan, Path(tmp) / f"overhead{name}", client=client)
        return ((time.perf_counter() - start) / runs,
                statistics.mean(r["wall_time_s"] for r in result.rows))
    return paired_overhead_on_one_worker(lambda: bare_seconds_per_run(plan), campaign, pairs)


def paired_parallel_efficiency(plan, tmp, pairs=4, warm=False):
    """The parallel efficiency with the drift taken out: on one two-worker cluster,
    campaigns on one of its workers and on both in turn
    (`pairs.paired_efficiency_on_two_workers`: 1 2 2 1, then 2 1 1 2). Everything a
    campaign costs is in it (the start, the end, the dispatch, the client's and
    scheduler's CPU beside two workers) except the cluster's start. warm: one campaign on
    both workers first, untimed (the first campaign on a new cluster is slower; the
    rounds, on new clusters, keep that)."""
    def campaign(client, name):
        return run_campaign(plan, Path(tmp) / f"pair{name}", client=client)
    return paired_efficiency_on_two_workers(
        campaign, pairs, warm=(lambda client: campaign(client, "warm")) if warm else None)


def require_arguments(runs, duration, pairs, reference_pairs, name=str):
    """bench_campaign's arguments, each refused in one line before any work starts that
    names it as `name(keyword)` (scripts/bench_campaign.py passes its flags' spelling)."""
    if runs < 2:
        raise ValueError(f"{name('runs')}: {runs} is invalid; give at least 2")
    if not duration > 0:
        raise ValueError(f"{name('duration')}: {duration} is invalid; give a positive time")
    require_pairs(name("pairs"), pairs)
    require_pairs(name("reference_pairs"), reference_pairs, none=True)


def _rounds(plan, rounds, tmp, pool, texts):
    """Each round's figures (`_round`), with the machine's scaling measured after it, and
    each cluster's start time by worker count."""
    rows, starts = [], {1: [], 2: []}
    for r in range(rounds):
        bare, campaigns = [bare_seconds_per_run(plan)], {}
        for w in (1, 2):
            campaigns[w] = _campaign_on_new_cluster(plan, w, Path(tmp) / f"w{w}r{r}")
            starts[w].append(campaigns[w]["cluster_start_s"])
            bare.append(bare_seconds_per_run(plan))
        row = _round(bare, campaigns[1], campaigns[2])
        row["machine_parallel_efficiency"] = machine_parallel_efficiency(pool, texts)
        rows.append(row)
    return rows, starts


def _round(bare, one, two):
    """One round's figures from its three bare measurements (before one worker, between,
    after two workers) and the two campaigns (`_campaign_on_new_cluster`). The one
    worker's overhead is split in two: outside the runs (dispatch, the campaign's start
    and end: its wall time per run less the mean in-run time; then that time's parts,
    `timeline`) and inside them (the in-run time against the bare runs'). Of the two
    workers: the share of their time spent inside runs, in the campaign's own window. Of
    each: the CPU this process (the client and the cluster's scheduler) spent a run."""
    one_ref, two_ref = (bare[0] + bare[1]) / 2, (bare[1] + bare[2]) / 2
    per_one, per_two = one["s_per_run"] / one_ref, two["s_per_run"] / two_ref
    outside = one["s_per_run"] - one["in_run_s"]
    return {"bare_simulate_s_per_run": statistics.mean(bare),
            "bare_spread": max(bare) / min(bare) - 1.0,
            "one_worker_s_per_run": one["s_per_run"], "two_workers_s_per_run": two["s_per_run"],
            "overhead_s_per_run": one["s_per_run"] - one_ref,
            "overhead_fraction_of_bare_run": per_one - 1.0,
            "outside_runs_s_per_run": outside,
            "outside_runs_fraction_of_bare_run": outside / one_ref,
            "one_worker_over_its_runs": one["s_per_run"] / one["in_run_s"],
            "one_worker_before_first_run_s": one["before_first_run_s"],
            "one_worker_after_last_row_s": one["after_last_row_s"],
            "one_worker_between_tasks_s": one["between_tasks_s"],
            "in_run_over_bare_run": one["in_run_s"] / one_ref,
            "parallel_efficiency": per_one / (2.0 * per_two),
            "one_worker_client_cpu_s_per_run": one["client_cpu_s_per_run"],
            "two_workers_client_cpu_s_per_run": two["client_cpu_s_per_run"],
            "two_workers_before_first_run_s": two["before_first_run_s"],
            "two_workers_after_last_row_s": two["after_last_row_s"],
            "two_workers_in_runs_fraction": two["in_run_s"] / (2.0 * two["s_per_run"])}
