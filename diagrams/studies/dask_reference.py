"""Dask's own cost on this machine for a reference task, beside the campaign benchmark's
figures: the same pairs (`pairs`) with a task that is only plain Python work of a run's
length, holding the GIL throughout, and returns a row as wide as a run's. No directory,
plan, YAML, store or diagram is involved, so where a campaign costs more than the
reference the difference is the project's (its output directory, plans and base YAML,
table, the runs' parse and their behaviour inside a worker). It is a reference, not a
lower bound: a run, which releases the GIL in its C++ simulation, can pay less than it
(README, Performance)."""

import statistics
import time

from baxter_nash.diagrams.studies.pairs import (paired_efficiency_on_two_workers,
                                              paired_overhead_on_one_worker)

CALIBRATION_ITERATIONS = 200_000


def python_work(iterations, width):
    """`iterations` steps of Python arithmetic, then a row of `width` numbers with its own
    `wall_time_s`, as a campaign's run returns it (campaign.run.run_row)."""
    start = time.perf_counter()
    x = 0.0
    for i in range(iterations):
        x += i * 1e-9
    row = {f"figure.{k}": x + k for k in range(width - 1)}
    row["wall_time_s"] = time.perf_counter() - start
    return row


def iterations_for(seconds):
    """The iterations `python_work` takes `seconds` for on this machine now (the fastest
    of three timings of a short batch)."""
    best = min(python_work(CALIBRATION_ITERATIONS, 1)["wall_time_s"] for _ in range(3))
    return max(1, round(seconds / best * CALIBRATION_ITERATIONS))


def _bare(iterations, width, tasks):
    start = time.perf_counter()
    for _ in range(tasks):
        python_work(iterations, width)
    return (time.perf_counter() - start) / tasks


def _campaign(client, iterations, width, tasks):
    """The tasks submitted at once and gathered as they finish, as run_campaign does:
    (wall time a task, the tasks' mean own time)."""
    from dask.distributed import as_completed
    start = time.perf_counter()
    futures = [client.submit(python_work, iterations, width, pure=False,
                             key=f"dask-reference-{k}-{time.time_ns()}") for k in range(tasks)]
    rows = [f.result() for f in as_completed(futures)]
    return ((time.perf_counter() - start) / tasks,
            statistics.mean(r["wall_time_s"] for r in rows))


def dask_reference(seconds, width, tasks, pairs=4):
    """Dask's cost for `tasks` reference tasks of `seconds` each returning `width` numbers:
    the per-task overhead on a one-worker cluster (`reference_overhead`) and the parallel
    efficiency on a two-worker one (`reference_efficiency`), each from pairs as the
    campaign benchmark takes its own."""
    iterations = iterations_for(seconds)
    return {"task_s": seconds, "iterations": iterations, "row_width": width,
            "overhead": reference_overhead(iterations, width, tasks, pairs),
            "efficiency": reference_efficiency(iterations, width, tasks, pairs)}


def reference_overhead(iterations, width, tasks, pairs):
    """The tasks bare here against a one-worker campaign of them, in pairs
    (`pairs.paired_overhead_on_one_worker`)."""
    return paired_overhead_on_one_worker(
        lambda: _bare(iterations, width, tasks),
        lambda client, name: _campaign(client, iterations, width, tasks), pairs,
        warm=lambda client: _campaign(client, iterations, width, 2))   # the first import


def reference_efficiency(iterations, width, tasks, pairs):
    """A campaign of the tasks on one and on both workers of a two-worker cluster, in
    pairs (`pairs.paired_efficiency_on_two_workers`)."""
    return paired_efficiency_on_two_workers(
        lambda client, name: _campaign(client, iterations, width, tasks), pairs,
        warm=lambda client: _campaign(client, iterations, width, 2))
