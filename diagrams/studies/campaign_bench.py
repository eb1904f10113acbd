"""What scripts/bench_campaign.py measures: a campaign's throughput with 1 and 2 local
workers, the parallel efficiency, and the per-run overhead against bare `simulate` calls
of the same scenarios in one process."""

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


def bare_seconds_per_run(plan):
    """Mean wall time of `simulate` over the campaign's scenarios, in this process."""
    from baxter_nash.analysis import IndefiniteWeightWarning
    from baxter_nash.diagrams.run.simulate import simulate
    runs = plan.runs()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IndefiniteWeightWarning)
        simulate(runs[0].scenario)                       # warm: imports, plan, caches
        start = time.perf_counter()
        for run in runs:
            simulate(run.scenario)
    return (time.perf_counter() - start) / len(runs)


def bench_campaign(runs=32, duration=4.0, workers=(1, 2)):
    """Runs per second per worker count (the cluster's start, its workers' imports
    included, timed apart: the campaign then runs on the started cluster), the
    parallel efficiency of the largest count, and the per-run overhead against bare
    `simulate` calls in one process."""
    out = {"runs": runs, "duration_s": duration, "workers": {}}
    with tempfile.TemporaryDirectory() as tmp:
        plan = _plan(runs, duration, tmp)
        bare = bare_seconds_per_run(plan)
        for w in workers:
            start = time.perf_counter()
            with dask_client(w) as client:
                start_s = time.perf_counter() - start
                t0 = time.perf_counter()
                run_campaign(plan, Path(tmp) / f"w{w}", client=client)
                wall = time.perf_counter() - t0
            out["workers"][w] = dict(campaign_s=wall, cluster_start_s=start_s,
                                     runs_per_s=runs / wall)
    one, most = out["workers"][workers[0]], out["workers"][workers[-1]]
    out["bare_simulate_s_per_run"] = bare
    out["campaign_s_per_run_one_worker"] = one["campaign_s"] / runs
    out["overhead_s_per_run"] = out["campaign_s_per_run_one_worker"] - bare
    out["overhead_fraction_of_bare_run"] = out["overhead_s_per_run"] / bare
    out["parallel_efficiency"] = most["runs_per_s"] / (workers[-1] / workers[0]
                                                        * one["runs_per_s"])
    return out
