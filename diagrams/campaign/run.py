"""Running a campaign on Dask: a LocalCluster with one worker per core by default, or
an existing cluster's scheduler; the same code path for both.

The client expands the campaign and plans the task once for each distinct plan input
(`plan_inputs`); each run goes to a worker as its base scenario's YAML text, its varied
values and its plan's arrays (about 2 kB: broadcasting them to the workers first cost
12 ms of the campaign's start), and the worker builds its own diagram from them (no
pydrake object crosses a process boundary). Short runs go several to a task
(`campaign.tasks`: Dask's CPU a task would otherwise take the workers' cores). A finished
task's runs are written at once (`ResultStore`); a worker that dies has its tasks
rescheduled by Dask elsewhere; a run that raises is recorded with status `error`.
"""

import contextlib
import functools
import json
import logging
import os
import re
import signal
import threading
import time
import traceback
import warnings
from dataclasses import dataclass

from baxter_nash.diagrams.campaign.plan import CampaignPlan, dump_campaign
from baxter_nash.diagrams.campaign.store import (CampaignDirectory, ResultStore, flatten,
                                                 record_session)
from baxter_nash.diagrams.campaign.tasks import group
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.run.metrics import table_row

STATUS = {"ok": "ok", "diverged": "unstable", "left_joint_limits": "limits",
          "task_failed": "task_failed"}
DROPPED = ("config", "versions", "schema", "joints", "ideal", "status", "controller")
WORKERS_MAX = 256
WARM_DURATION_S = 0.1
DASHBOARD = ":0"     # a free port: None still binds 8787, and a second campaign warns
# Dask's own sampling in every worker (a stack profile every 10 ms, a GIL probe every
# 1 ms, the memory read every 100 ms, the system's counters with the disk's every 0.5 s,
# the event loop's tick every 20 ms) costs CPU the runs need when a worker has each core,
# and each wake-up takes the GIL from the running task: off, or rarer, for our
# LocalCluster (measured in a worker: 5.2 to 6.3 ms of other threads' CPU per 0.12 s run
# with only the first three changed, 3.8 to 4.2 ms with all).
QUIET_WORKERS = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.system-monitor.gil.enabled": False,
                 "distributed.worker.memory.monitor-interval": "1s",
                 "distributed.admin.system-monitor.interval": "5s",
                 "distributed.admin.system-monitor.disk": False,
                 "distributed.admin.tick.interval": "1s"}


def run_row(scenario, plan=None):
    """Simulate one scenario; its results row (status, flattened metrics, wall time).
    Never raises for a failing run: its status is then `error` with the message."""
    from baxter_nash.analysis import IndefiniteWeightWarning
    from baxter_nash.diagrams.run.simulate import simulate
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IndefiniteWeightWarning)
            result = simulate(scenario, plan=plan)
        row = _metrics_row(result.metrics)
    except Exception as exc:       # the run's failure is its result, not the campaign's
        row = {"status": "error", "error": f"{type(exc).__name__}: {exc}".splitlines()[0],
               "error_where": traceback.format_exc(limit=-1).strip().splitlines()[0]}
    row["wall_time_s"] = time.perf_counter() - start
    return row


def _metrics_row(metrics):
    s = metrics["status"]
    row = {"status": STATUS[s["status"]], "status_detail": s["detail"] or None,
           "status_time_s": s["time_s"], "status_joint": s["joint"]}
    row.update(flatten({k: v for k, v in metrics.items() if k not in DROPPED}))
    figures = table_row(metrics)
    row["tracking_error_rms_max_rad"] = figures["tracking_error_rms_max_rad"]
    row["tracking_error_rms_after_settling_max_rad"] = \
        figures["tracking_error_rms_after_settling_max_rad"]
    for k, ratio in enumerate(figures["cost_ratio"] or []):
        row[f"cost_ratio.{k + 1}"] = ratio
    return row


@functools.lru_cache(maxsize=16)
def _base_scenario(base_yaml):
    """A base scenario parsed once per worker (its YAML costs 10 % of a short run)."""
    from baxter_nash.diagrams.scenario import load_scenario_text
    return load_scenario_text(base_yaml, "campaign base")


def execute(base_yaml, values, plan_arrays):
    """The worker's task: a run from its base scenario's YAML, its varied values (plain
    numbers, campaign.plan.with_values) and the plan's arrays, on one BLAS thread (a
    worker per core: more threads would only contend for the cores)."""
    from baxter_nash.analysis.threads import one_blas_thread
    from baxter_nash.diagrams.campaign.plan import with_values
    from baxter_nash.diagrams.loop.task import plan_from_arrays
    scenario = with_values(_base_scenario(base_yaml), values).validate()
    with one_blas_thread():
        return run_row(scenario, None if plan_arrays is None else plan_from_arrays(plan_arrays))


def execute_group(arguments):
    """A task of several runs: `execute` for each one's arguments, their rows in order."""
    return [execute(*args) for args in arguments]


def _plans(runs):
    """{plan inputs: the plan's arrays} for every distinct plan the runs need."""
    from baxter_nash.diagrams.loop.closed_loop import plan_inputs
    from baxter_nash.diagrams.loop.task import plan_arrays, plan_pick_and_place
    return {key: plan_arrays(plan_pick_and_place(*key))
            for key in sorted({plan_inputs(r.scenario) for r in runs}, key=repr)}


def check_cluster_options(workers, scheduler):
    """ConfigError for a worker count out of range or given with a scheduler."""
    if scheduler and workers:
        raise ConfigError("--workers: applies to the local cluster; with --scheduler the "
                          "cluster's own workers run the campaign")
    if workers is not None and not 1 <= workers <= WORKERS_MAX:
        raise ConfigError(f"--workers: {workers} is invalid; give 1 to {WORKERS_MAX}")
    if scheduler:
        check_scheduler(scheduler)


def check_scheduler(scheduler):
    """ConfigError unless `scheduler` is a Dask address (tcp://host:port, ...) or a
    readable scheduler file (JSON with an address)."""
    fix = "give the scheduler's address (e.g. tcp://127.0.0.1:8786) or its scheduler file"
    if re.match(r"^[a-z][a-z0-9+]*://\S+$", scheduler):
        return
    if not os.path.exists(scheduler):
        raise ConfigError(f"--scheduler: {scheduler!r} is neither an address nor a file; {fix}")
    try:
        with open(scheduler) as f:
            info = json.load(f)
    except (OSError, ValueError, UnicodeDecodeError):
        raise ConfigError(f"--scheduler: {scheduler} is not a Dask scheduler file (JSON); "
                          f"{fix}") from None
    if not isinstance(info, dict) or not isinstance(info.get("address"), str):
        raise ConfigError(f"--scheduler: {scheduler} has no scheduler address; {fix}")


@contextlib.contextmanager
def dask_client(workers=None, scheduler=None):
    """A Dask client: of a new LocalCluster (`workers` processes, default one per core,
    one thread each) or of the cluster at `scheduler` (an address or scheduler file)."""
    from dask.distributed import Client, LocalCluster
    check_cluster_options(workers, scheduler)
    if scheduler:
        kind = "scheduler_file" if os.path.isfile(scheduler) else "address"
        try:
            client = Client(**{kind: scheduler}, timeout="10s")
        except Exception as exc:        # Dask raises OSError, TimeoutError, ValueError, ...
            raise ConfigError(f"--scheduler: cannot reach {scheduler}: "
                              f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                              ) from None
        with client:
            yield client
        return
    import dask
    n = workers or os.cpu_count() or 1
    with _workers_ignore_sigint(), dask.config.set(QUIET_WORKERS):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=DASHBOARD, silence_logs=logging.ERROR)
    with cluster, Client(cluster) as client:
        client.run(warm_worker)
        client.run(quiet_heartbeat_race)
        yield client


def warm_worker():
    """Import what a run needs and simulate the default scenario's first 0.1 s, once per
    worker as the cluster starts (about 2 s a process, which each worker's first run
    would otherwise pay), as `execute` runs a run; returns the warm run's status ("ok"),
    and raises where it failed, since every run would then fail too."""
    import dataclasses
    from baxter_nash.analysis.threads import one_blas_thread
    from baxter_nash.diagrams.scenario import Scenario
    with one_blas_thread():
        row = run_row(dataclasses.replace(Scenario(), duration=WARM_DURATION_S))
    if row["status"] != "ok":
        raise RuntimeError(f"the campaign worker's warm run failed: {row.get('error')}")
    return row["status"]


class HeartbeatRace(logging.Filter):
    """Drops the worker's "Failed to communicate with scheduler during heartbeat." and
    its traceback (an OSError from a heartbeat in flight as the scheduler closes, at a
    campaign's end or a Ctrl-C; upstream dask/distributed 7105, 7192). The worker logs it
    and carries on; a scheduler really lost fails the campaign's own futures."""
    MESSAGE = "Failed to communicate with scheduler during heartbeat."

    def filter(self, record):
        return record.getMessage() != self.MESSAGE


def quiet_heartbeat_race():
    """Install `HeartbeatRace` on this worker's `distributed.worker` logger, once."""
    log = logging.getLogger("distributed.worker")
    if not any(isinstance(f, HeartbeatRace) for f in log.filters):
        log.addFilter(HeartbeatRace())


@contextlib.contextmanager
def _workers_ignore_sigint():
    """Worker processes started inside inherit SIGINT ignored: a Ctrl-C on the terminal
    reaches the whole process group, and only this process should answer it (it cancels
    the runs and closes the cluster)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@dataclass
class CampaignResult:
    rows: list                  # every run's row, by index
    ran: int                    # runs executed now (the rest were resumed)
    wall_time_s: float
    workers: int
    tasks: int                  # the Dask tasks the runs executed now went in
    sessions: list              # every invocation that ran runs (campaign_store.SESSIONS)


def _labelled(run, row):
    return {**row, "index": run.index, "controller": run.label, "point": run.point,
            "sample": run.sample, **run.values}


def _killed_row(exc):
    return {"status": "error", "error": f"{type(exc).__name__}: {exc}".splitlines()[0],
            "wall_time_s": None}


def task_arguments(plan, runs):
    """[(run, the arguments `execute` takes for it: its base scenario's YAML, its varied
    values, its plan's arrays)], each base dumped and each plan made once."""
    from baxter_nash.diagrams.loop.closed_loop import plan_inputs
    from baxter_nash.diagrams.scenario import dump_scenario
    plans = _plans(runs)
    bases = {c: dump_scenario(plan.base_of(c)) for c in {r.controller for r in runs}}
    return [(r, (bases[r.controller], r.values, plans[plan_inputs(r.scenario)]))
            for r in runs]


def worker_threads(client):
    """The cluster's worker threads, all workers together (1 while none has joined: a
    scheduler's workers may connect after the campaign starts)."""
    return max(1, sum(w["nthreads"] for w in client.scheduler_info()["workers"].values()))


def _submit(client, arguments):
    """{future: its runs} for [(run, its `execute` arguments)] (`task_arguments`), the
    runs grouped into tasks by `campaign.tasks.group`."""
    groups = group(arguments, [r.scenario.duration for r, _ in arguments],
                   worker_threads(client))
    return {client.submit(execute_group, [args for _, args in g],
                          key=f"baxter-nash-runs-{g[0][0].index}-{len(g)}-{os.getpid()}-"
                              f"{time.time_ns()}", pure=False): [r for r, _ in g]
            for g in groups}


def _gather(client, futures, store, progress, on_row, total, resumed):
    from dask.distributed import as_completed
    done, failed, start = resumed, 0, time.perf_counter()
    try:
        for future in as_completed(futures):
            runs = futures.pop(future)
            try:
                rows = future.result()
            except Exception as exc:   # the task itself was lost (e.g. KilledWorker)
                rows = [_killed_row(exc)] * len(runs)
            for run, row in zip(runs, rows):
                row = _labelled(run, row)
                store.add(row)
                done += 1
                failed += row["status"] != "ok"
                on_row(row)
            if progress is not None:
                elapsed = time.perf_counter() - start
                rate = (done - resumed) / elapsed if elapsed > 0 else 0.0
                progress(done, total, failed, (total - done) / rate if rate else None)
    finally:
        client.cancel(list(futures))


def run_campaign(plan: CampaignPlan, out, resume=False, overwrite=False, workers=None,
                 scheduler=None, client=None, progress=None, on_row=None):
    """Run every run of `plan` not yet in `out` and write the table (see campaign_store).

    client: use this Dask client (tests); else one of `dask_client(workers, scheduler)`.
    progress(done, total, failed, seconds_left); on_row(row) after each run is written.
    """
    runs = plan.runs()
    if client is None:
        check_cluster_options(workers, scheduler)
    directory = CampaignDirectory(out, dump_campaign(plan.campaign), resume, overwrite)
    start = time.perf_counter()
    with directory:
        store = ResultStore(directory.target)
        done = store.done()
        todo = [r for r in runs if r.index not in done]
        arguments = task_arguments(plan, todo)
        def written(row):
            directory.keep()
            if on_row is not None:
                on_row(row)
        with (contextlib.nullcontext(client) if client is not None
              else dask_client(workers, scheduler)) as c:
            n_workers = len(c.scheduler_info()["workers"])
            futures = _submit(c, arguments)
            n_tasks = len(futures)
            try:
                _gather(c, futures, store, progress, written, plan.size, len(done))
            finally:
                rows = store.close()
                wall = time.perf_counter() - start
                sessions = record_session(directory.target, len(rows) - len(done), wall,
                                          n_workers)
    return CampaignResult(rows, len(todo), wall, n_workers, n_tasks, sessions)
