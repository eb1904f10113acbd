"""What the performance round changed keeps the numbers: the welded world simulated
without geometry or scene moves exactly as with them, the limits are checked at the log's
resolution, small solves run on one BLAS thread, and a campaign's rows survive a torn
line. (The timings themselves are measured by scripts/bench_simulation.py.)"""

import dataclasses
import json

import numpy as np
import pytest

from baxter_nash import diagrams
from baxter_nash.analysis import games, solve_nash_care
from baxter_nash.analysis.threads import one_blas_thread, small_matrices
from baxter_nash.diagrams.campaign.store import PARTS, ROWS, ResultStore
from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
from baxter_nash.diagrams.run.simulate import LimitsCheck, check_times, run_loop
from baxter_nash.diagrams.world import welded


class _WithGeometry(welded.Welded):
    """The welded world as it was simulated before: with its SceneGraph."""

    def add_to(self, builder, scenario, geometry=False):
        return welded.add_welded_world(builder, scenario, geometry=True)


def test_the_welded_world_moves_the_same_without_its_geometry_and_scene(measured):
    scenario = diagrams.Scenario(duration=4.0, plant=diagrams.ArmDeviation(mass_scale=1.1))
    bare = run_loop(build_closed_loop(scenario))
    drawn = run_loop(build_closed_loop(dataclasses.replace(scenario, world=_WithGeometry())))
    assert bare.loop.world_parts.scene_graph is None and bare.loop.world_parts.scene is None
    assert drawn.loop.world_parts.scene_graph is not None
    assert drawn.loop.plant.HasBodyNamed("obstacle")
    assert not bare.loop.plant.HasBodyNamed("obstacle")
    gap = float(np.max(np.abs(bare.q - drawn.q)))
    measured("max |q without geometry and scene - q with them| over 4 s (rad)", gap)
    assert np.array_equal(bare.t, drawn.t) and gap == 0.0


def test_check_times_fall_on_logging_instants():
    ends = check_times(24.0, 0.01)
    k = np.round(ends / 0.01).astype(int)
    assert ends[-1] == 24.0 and np.all(np.diff(ends) > 0)
    # the same doubles as Drake's periodic event times k * period: no extra step
    assert np.array_equal(ends[:-1], k[:-1] * 0.01)
    assert np.allclose(np.diff(ends), 0.25)
    assert list(check_times(1.0, 0.5)) == [0.25, 0.5, 0.75, 1.0]     # a coarse log


def test_the_first_logged_sample_out_of_bounds_is_the_departure():
    loop = build_closed_loop(diagrams.Scenario(duration=0.5), log=False)
    check = LimitsCheck(loop)
    n = loop.n
    t = np.arange(6) * 0.01
    X = np.tile(loop.x0, (6, 1))
    assert check.departure(t, X) is None
    upper = loop.limits["upper"]
    X[3, 2] = upper[2] + 2e-3                  # past the margin of 1e-3 rad
    X[4, n + 5] = 20 * loop.limits["velocity"][5]
    found = check.departure(t, X)
    assert (found.status, found.time_s, found.joint) == ("left_joint_limits", 0.03, "E0")
    X[3, 2] = upper[2] + 5e-4                  # within the margin: not yet left
    found = check.departure(t, X)
    assert (found.status, found.time_s, found.joint) == ("diverged", 0.04, "W1")
    X[1, 0] = np.nan
    assert check.departure(t, X).time_s == 0.01


def test_a_last_stretch_without_a_logged_sample_is_checked():
    """A duration 5 ms past the last check (log period 10 ms) logs nothing in its last
    stretch: the check finds nothing to check there and the run ends ok."""
    assert list(check_times(0.255, 0.01)) == [0.25, 0.255]
    result = run_loop(build_closed_loop(diagrams.Scenario(duration=0.255)))
    assert result.status.ok and result.t[-1] == 0.25


def _blas_threads():
    from threadpoolctl import threadpool_info
    return {p["filepath"]: p["num_threads"] for p in threadpool_info()
            if p["user_api"] == "blas"}


def test_small_matrix_solves_run_on_one_blas_thread_and_restore_the_callers(monkeypatch):
    from threadpoolctl import threadpool_limits
    from baxter_nash.analysis import coupled_riccati
    with threadpool_limits(2, user_api="blas"):
        before = _blas_threads()
        seen = small_matrices(_blas_threads)()
        after = _blas_threads()
    assert set(seen.values()) == {1}
    assert after == before and set(before.values()) == {2}
    with one_blas_thread():
        assert set(_blas_threads().values()) == {1}
    in_newton, newton = [], coupled_riccati.newton
    monkeypatch.setattr(coupled_riccati, "newton",
                        lambda *a, **k: in_newton.append(_blas_threads()) or newton(*a, **k))
    game = games.paper_game(quiet=True)
    with threadpool_limits(2, user_api="blas"):
        assert solve_nash_care(game, method="newton").residual < 1e-12   # the whole game
        assert set(_blas_threads().values()) == {2}
    assert in_newton and all(set(t.values()) == {1} for t in in_newton)


def test_a_torn_row_line_is_skipped_and_the_rest_kept(tmp_path):
    store = ResultStore(tmp_path)
    for k in range(3):
        store.add({"index": k, "status": "ok", "wall_time_s": 0.1 * k, "x": float("nan")})
    with open(tmp_path / PARTS / ROWS, "a") as f:
        f.write(json.dumps({"index": 3, "status": "ok"})[:9])     # a kill mid-line
    again = ResultStore(tmp_path)
    assert sorted(again.done()) == [0, 1, 2]
    rows = again.close()
    assert [r["index"] for r in rows] == [0, 1, 2] and np.isnan(rows[2]["x"])
    assert not (tmp_path / PARTS).exists()
    assert sorted(ResultStore(tmp_path, create=False).done()) == [0, 1, 2]



def test_the_campaign_benchmark_splits_the_overhead_outside_and_inside_the_runs():
    """By hand: bare runs of 0.10, 0.12 and 0.11 s around the campaigns, 0.13 s a run on
    one worker of which 0.12 s inside the run, 0.07 s a run on two of which 0.119 s
    inside each run (two at a time: 0.119 / 0.14 of the workers' time)."""
    from baxter_nash.diagrams.studies.campaign_bench import _round
    one = {"s_per_run": 0.13, "in_run_s": 0.12, "before_first_run_s": 0.05,
           "after_last_row_s": 0.02, "between_tasks_s": 0.003, "client_cpu_s_per_run": 0.004}
    two = {"s_per_run": 0.07, "in_run_s": 0.119, "before_first_run_s": 0.06,
           "after_last_row_s": 0.01, "client_cpu_s_per_run": 0.005}
    row = _round([0.10, 0.12, 0.11], one, two)
    assert row["overhead_s_per_run"] == pytest.approx(0.02)
    assert row["overhead_fraction_of_bare_run"] == pytest.approx(0.02 / 0.11)
    assert row["outside_runs_s_per_run"] == pytest.approx(0.01)
    assert row["outside_runs_fraction_of_bare_run"] == pytest.approx(0.01 / 0.11)
    assert row["in_run_over_bare_run"] == pytest.approx(0.12 / 0.11)
    assert row["parallel_efficiency"] == pytest.approx((0.13 / 0.11) / (2 * 0.07 / 0.115))
    assert row["two_workers_in_runs_fraction"] == pytest.approx(0.85)
    assert row["one_worker_over_its_runs"] == pytest.approx(0.13 / 0.12)
    assert (row["one_worker_before_first_run_s"], row["one_worker_between_tasks_s"],
            row["two_workers_after_last_row_s"]) == (0.05, 0.003, 0.01)
    assert (row["one_worker_client_cpu_s_per_run"],
            row["two_workers_client_cpu_s_per_run"]) == (0.004, 0.005)


def test_a_campaigns_timeline_is_read_from_its_tasks_arrivals():
    """By hand: tasks arriving at 0.15, 0.26 and 0.38 s of a 0.40 s campaign, their runs
    0.10, 0.10 and 0.11 s long: the first run started at 0.05 s, the last row came
    0.02 s before the end, the gaps between a task and the next one's start are 0.01 s."""
    from baxter_nash.diagrams.studies.campaign_bench import timeline
    t = timeline([(0.15, 0.10), (0.26, 0.10), (0.38, 0.11)], 0.40, one_worker=True)
    assert t["before_first_run_s"] == pytest.approx(0.05)
    assert t["after_last_row_s"] == pytest.approx(0.02)
    assert t["between_tasks_s"] == pytest.approx(0.01)
    assert "between_tasks_s" not in timeline([(0.15, 0.10), (0.16, 0.10)], 0.2, False)


def test_rows_are_folded_into_the_tasks_that_carried_them(tmp_path):
    """By hand: eight 2 s runs make two tasks of four on one thread (8 s of simulation a
    task): runs 0 to 3 arriving from 0.40 s after 0.1 s of running each make one task
    arriving at 0.40 s with 0.4 s of runs, runs 4 to 7 one at 0.81 s with 0.41 s."""
    from baxter_nash.diagrams.studies.campaign_bench import _plan, task_arrivals
    plan = _plan(8, 2.0, tmp_path)
    rows = [(0.40, 0, 0.1), (0.40, 1, 0.1), (0.41, 2, 0.1), (0.41, 3, 0.1),
            (0.81, 4, 0.1), (0.81, 5, 0.11), (0.81, 6, 0.1), (0.82, 7, 0.1)]
    tasks = task_arrivals(rows, plan, 1)
    assert [t for t, _ in tasks] == [0.40, 0.81]
    assert [in_run for _, in_run in tasks] == pytest.approx([0.4, 0.41])
    assert len(task_arrivals(rows, plan, 2)) == 4          # two tasks a thread at least


def test_the_drift_free_figures_are_the_paired_medians_and_the_parts_product():
    """By hand: one worker takes 1.08 times its runs' time a run, a run in the worker
    0.98 times the same run here: from its parts the overhead is 1.08 * 0.98 - 1 =
    5.84 %; the targets' figures are the paired campaigns' medians."""
    from baxter_nash.diagrams.studies.campaign_bench import drift_free
    f = drift_free({"one_worker_over_its_runs": 1.08}, {"median": 0.98}, {"median": 1.05},
                   {"median": 0.07}, {"median": 0.93})
    assert f["overhead_fraction_from_parts"] == pytest.approx(0.0584)
    assert f["overhead_fraction_of_bare_run_paired"] == 0.07
    assert f["parallel_efficiency_paired"] == 0.93


def test_paired_bare_runs_and_campaigns_give_an_overhead(tmp_path):
    """Two pairs (bare, campaign, campaign, bare and the reverse) of two runs of 1 s
    (about 45 ms each): a campaign's start and end of about 60 ms make its run cost
    about 30 ms more (about 0.6); at or below 0, or above 3, the two sides ran different
    work. The runs inside the campaigns take less than the campaigns do a run."""
    from baxter_nash.diagrams.studies.campaign_bench import _plan, paired_overhead
    f = paired_overhead(_plan(2, 1.0, tmp_path), tmp_path, pairs=2)
    assert f["pairs"] == 2 and 0.0 < f["quartiles"][0] <= f["quartiles"][1] < 3.0
    assert 0.5 < f["in_campaign_run_over_bare_run"]["median"] < 1.0 + f["median"]


TWO_CORES_FREE = 0.85     # two processes at once each this fast as one alone, or faster


def _two_cores_at_once():
    """This machine's two cores now: plain Python work of 0.3 s in one spawned process
    alone, then in two at once, the time alone over the mean of the two (about 1 where
    the cores do not slow each other; 0.61 to 0.75 in the disturbed minutes of
    2026-12-22 15:13 to 15:40 UTC, where the benchmark's two bare runs at once took 1.33
    and 1.64 times one alone)."""
    import concurrent.futures
    import multiprocessing
    import statistics
    from baxter_nash.diagrams.studies.dask_reference import iterations_for, python_work
    n = iterations_for(0.3)
    with concurrent.futures.ProcessPoolExecutor(
            2, mp_context=multiprocessing.get_context("spawn")) as pool:
        for f in [pool.submit(python_work, n // 10, 1) for _ in range(2)]:
            f.result()
        alone = pool.submit(python_work, n, 1).result()["wall_time_s"]
        both = [pool.submit(python_work, n, 1) for _ in range(2)]
        return alone / statistics.mean(f.result()["wall_time_s"] for f in both)


def assert_parallel(measure, bound):
    """measure() (a first quartile of paired efficiencies) above bound, at the first or a
    second try. Broken, two workers no faster than one give about 0.5 every time. Where
    both tries fall short, this machine's two cores are measured (`_two_cores_at_once`):
    below TWO_CORES_FREE two working workers and two no faster than one give about the
    same efficiency, and the test says so and skips; otherwise it fails."""
    quartiles = [measure()]
    if quartiles[0] <= bound:
        quartiles.append(measure())
    if quartiles[-1] > bound:
        return
    cores = _two_cores_at_once()
    if cores < TWO_CORES_FREE:
        pytest.skip(f"efficiencies {quartiles} undecided: two processes at once ran "
                    f"{cores:.2f} times as fast as one alone (below {TWO_CORES_FREE})")
    assert quartiles[-1] > bound, f"two cores free ({cores:.2f}), efficiencies {quartiles}"


def test_an_efficiency_short_of_its_bound_fails_unless_the_cores_were_busy(monkeypatch):
    """A second try may pass; two short tries fail with two cores free and skip, saying
    so, where the machine could not run two processes at once."""
    import sys
    module = sys.modules[__name__]
    tries = iter([0.5, 0.7])
    assert_parallel(lambda: next(tries), 0.65)
    assert next(tries, None) is None                  # both tries taken
    monkeypatch.setattr(module, "_two_cores_at_once", lambda: 0.98)
    with pytest.raises(AssertionError, match="two cores free"):
        assert_parallel(lambda: 0.5, 0.65)
    monkeypatch.setattr(module, "_two_cores_at_once", lambda: 0.61)
    with pytest.raises(pytest.skip.Exception, match="undecided: two processes at once ran 0.61"):
        assert_parallel(lambda: 0.5, 0.65)


@pytest.mark.wallclock     # two workers need both cores: another test beside them drops it
def test_paired_campaigns_on_one_and_two_workers_give_an_efficiency(tmp_path_factory):
    """Two pairs of campaigns (1 2 2 1, 2 1 1 2) on one warmed cluster: each pair's
    efficiency lies well above a half, which two workers no faster than one would give
    (the one worker's campaigns not held to one worker), and not far above 1. Sixteen runs
    of 2 s, four to a task (campaign.tasks), each worker holding two tasks of about 0.3 s,
    gave first quartiles of 0.76 to 0.95 in eight runs (2026-12-22, 14:00 UTC); with the
    one-worker campaigns let onto both workers, 0.44 and 0.48. (One run a task it was 0.80
    to 0.89 and 0.49 to 0.51; eight runs of 2 s one a task once gave 0.67.)"""
    from baxter_nash.diagrams.studies.campaign_bench import _plan, paired_parallel_efficiency
    def measure():
        directory = tmp_path_factory.mktemp("try")     # a try never meets another's output
        f = paired_parallel_efficiency(_plan(16, 2.0, directory), directory, pairs=2,
                                       warm=True)
        assert f["pairs"] == 2 and f["quartiles"][0] <= f["quartiles"][1] < 1.3
        return f["quartiles"][0]
    assert_parallel(measure, 0.65)


def test_paired_efficiency_holds_the_one_worker_campaigns_and_leaves_the_two_free():
    """The one-worker campaigns run under a restriction to the cluster's first worker, and
    their tasks land there; the two-worker campaigns run under none, as a real campaign
    does (restricted tasks are never queued on Dask's scheduler: pairs module). Checked on
    the cluster: the annotations each campaign sees and the workers that hold its results."""
    import dask
    from baxter_nash.diagrams.studies.pairs import paired_efficiency_on_two_workers
    seen = []

    def campaign(client, name):
        futures = [client.submit(sum, [k, 1], pure=False) for k in range(4)]
        client.gather(futures)
        holders = {w for ws in client.who_has(futures).values() for w in ws}
        seen.append((name[-1], dask.get_annotations().get("workers"), holders))
    paired_efficiency_on_two_workers(campaign, pairs=2)
    first = {tuple(workers)[0] for kind, workers, _ in seen if kind == "1"}
    assert [kind for kind, _, _ in seen] == list("12212112") and len(first) == 1
    assert all(holders <= first for kind, _, holders in seen if kind == "1")
    assert all(workers is None for kind, workers, _ in seen if kind == "2")


def test_paired_ratios_give_their_median_and_quartiles():
    from baxter_nash.diagrams.studies.pairs import paired_figures
    f = paired_figures([1.2, 0.9, 1.3, 1.0, 1.1])
    assert f == {"median": pytest.approx(1.1), "quartiles": [pytest.approx(1.0),
                                                              pytest.approx(1.2)], "pairs": 5,
                 "median_interval": [0.9, 1.3], "median_interval_confidence": 1 - 2 / 32,
                 "ratios": [1.2, 0.9, 1.3, 1.0, 1.1]}


@pytest.mark.parametrize("n, k, confidence", [(4, 1, 0.875), (5, 1, 0.9375),
                                               (8, 2, 1 - 18 / 256), (12, 3, 1 - 158 / 4096)])
def test_a_median_interval_holds_the_median_as_often_as_its_confidence_says(n, k, confidence):
    """By hand, the interval's order statistics (k-th from each end, the narrowest at 0.9 or
    more, else the range) and their confidence, 1 - 2 P(Binomial(n, 1/2) < k); then
    against sampling: intervals of n draws of a skewed distribution (lognormal, median 1)
    hold its median in that fraction of 40,000 trials (standard error under 0.002)."""
    from baxter_nash.diagrams.studies.pairs import median_interval
    xs = list(range(n, 0, -1))
    assert median_interval(xs) == ([k, n + 1 - k], pytest.approx(confidence))
    draws = np.sort(np.random.default_rng(n).lognormal(0.0, 0.8, size=(40_000, n)), axis=1)
    held = np.mean((draws[:, k - 1] <= 1.0) & (draws[:, n - k] >= 1.0))
    assert held == pytest.approx(confidence, abs=0.01)


def _pairs(*intervals):
    """Paired figures with these median intervals, each median at its interval's middle."""
    return [{"median": (lo + hi) / 2, "median_interval": [lo, hi],
             "median_interval_confidence": 0.875} for lo, hi in intervals]


def test_a_verdict_is_settled_only_where_the_median_intervals_lie_on_one_side_of_its_bound():
    """By hand, for the overhead's at most 0.1 and the efficiency's at least 0.9: a
    target that holds is settled when every run length's median interval lies within the
    bound; one that misses, when some length's whole interval lies beyond it; a target
    not measured in pairs has no such verdict. The benchmark's summary says each in a line."""
    from baxter_nash.diagrams.studies.performance import verdict_lines, verdicts
    overhead, efficiency = ("campaign_overhead_fraction_of_bare_run",
                            "campaign_parallel_efficiency_two_workers")
    cases = [  # (overhead's intervals, efficiency's intervals, (holds, settled) of each)
        (((0.02, 0.08), (0.05, 0.09)), ((0.91, 0.99), (0.92, 0.95)), (True, True), (True, True)),
        (((0.02, 0.08), (0.05, 0.12)), ((0.85, 0.99), (0.92, 0.95)), (True, False), (True, False)),
        (((0.11, 0.2), (0.05, 0.09)), ((0.8, 0.89), (0.92, 0.95)), (False, True), (False, True)),
        (((0.08, 0.2), (0.05, 0.09)), ((0.8, 0.95), (0.92, 0.95)), (False, False),
         (False, False))]
    for o, e, o_verdict, e_verdict in cases:
        pairs = {overhead: _pairs(*o), efficiency: _pairs(*e)}
        figures = {overhead: max(f["median"] for f in pairs[overhead]),
                   efficiency: min(f["median"] for f in pairs[efficiency]),
                   "nash_solve_over_lqr": 2.0}
        v = verdicts(figures, pairs)
        assert (v[overhead]["holds"], v[overhead]["settled"]) == o_verdict, o
        assert (v[efficiency]["holds"], v[efficiency]["settled"]) == e_verdict, e
        assert v[overhead]["median_intervals"] == [list(r) for r in o]
        assert v[overhead]["confidence"] == 0.875
    lines = verdict_lines(verdicts(figures, pairs))
    assert "campaign_overhead_fraction_of_bare_run: 0.14 (at most 0.1): misses, not settled by "\
        "its pairs (confidence 0.875)" in lines
    assert "campaign_parallel_efficiency_two_workers: 0.875 (at least 0.9): misses, not " \
        "settled by its pairs (confidence 0.875)" in lines
    assert "nash_solve_over_lqr: 2 (at most 5): holds" in lines
    assert "contact_main_job_real_time_factor: not measured (at least 4)" in lines
    assert verdicts({"nash_solve_over_lqr": 2.0})["nash_solve_over_lqr"] == {
        "measured": 2.0, "target": "at most 5", "holds": True,
        "median_intervals": None, "confidence": None, "settled": None}


def test_a_runs_own_time_lies_inside_its_campaigns(tmp_path):
    """The in-run time the split uses is each row's own clock: a run of a campaign on a
    worker cannot take longer than the campaign did per run, and the campaign's
    timeline parts lie inside its wall time."""
    from baxter_nash.diagrams.studies.campaign_bench import _campaign_on_new_cluster, _plan
    plan = _plan(2, 0.5, tmp_path)
    c = _campaign_on_new_cluster(plan, 1, tmp_path / "out")
    assert c["cluster_start_s"] > 0 and 0 < c["in_run_s"] < c["wall_s"] / 2
    assert c["s_per_run"] == pytest.approx(c["wall_s"] / 2)
    parts = c["before_first_run_s"] + c["after_last_row_s"] + c["between_tasks_s"]
    assert c["before_first_run_s"] > 0     # a gap may be below 0: rows return late
    assert 0 < c["client_cpu_s_per_run"] < c["wall_s"]
    assert parts + 2 * c["in_run_s"] == pytest.approx(c["wall_s"])


def test_a_worker_runs_paired_against_this_process_and_against_two_at_once(tmp_path):
    """The paired comparisons run every run of the plan once on each side in each pass;
    the same run costs about the same on both (a factor of two apart would mean the two
    sides ran different work, or the two at once ran on one core)."""
    from baxter_nash.diagrams.studies.campaign_bench import (
        _plan, paired_in_run_over_bare_run, paired_two_at_once_over_alone)
    plan = _plan(2, 0.5, tmp_path)
    inside = paired_in_run_over_bare_run(plan, passes=2)
    assert inside["pairs"] == 4 and 0.5 < inside["median"] < 2.0
    cores = paired_two_at_once_over_alone(plan, passes=1)
    assert cores["pairs"] == 2 and 0.5 < cores["median"] < 2.0


def test_a_campaign_worker_is_warmed_by_a_run_that_succeeds():
    """The warm run once shortened the task's plan below the joints' speed limits, so it
    failed at validation and warmed nothing; it must simulate and finish ok."""
    from baxter_nash.diagrams.campaign.run import WARM_DURATION_S, warm_worker
    assert warm_worker() == "ok"
    assert 0 < WARM_DURATION_S < diagrams.Scenario().duration


def test_the_local_clusters_workers_run_with_dasks_sampling_quietened():
    """Every sampler QUIET_WORKERS slows or stops must be so inside the worker processes
    (the setting is made as the cluster starts, and a worker spawned outside it would
    keep Dask's defaults: a tick every 20 ms, a GIL probe every 1 ms, ...)."""
    import dask
    import distributed  # noqa: F401  (its defaults enter dask's config)
    from baxter_nash.diagrams.campaign.run import QUIET_WORKERS, dask_client
    assert dask.config.get("distributed.admin.tick.interval") != QUIET_WORKERS[
        "distributed.admin.tick.interval"]                  # not so in this process
    with dask_client(1) as client:
        seen = client.run(lambda: {k: dask.config.get(k) for k in QUIET_WORKERS})
    assert list(seen.values()) == [QUIET_WORKERS]


def test_the_heartbeat_race_filter_drops_distributeds_own_message_and_only_it():
    """The message is the one Dask's worker logs (read from its source), and the filter
    drops it with its traceback while the worker's other errors still reach a handler."""
    import inspect
    import logging
    import distributed.worker
    from baxter_nash.diagrams.campaign.run import HeartbeatRace
    source = inspect.getsource(distributed.worker.Worker.heartbeat)
    assert f'"{HeartbeatRace.MESSAGE}"' in source
    log = logging.getLogger("baxter_nash.test.heartbeat")
    seen = []
    handler = logging.Handler()
    handler.emit = seen.append
    log.addHandler(handler)
    log.addFilter(HeartbeatRace())
    try:
        for message in (HeartbeatRace.MESSAGE, "Unexpected exception during heartbeat. "
                        "Closing worker."):
            try:
                raise OSError("Stream is closed")
            except OSError:
                log.exception(message)
    finally:
        log.removeHandler(handler)
    assert [r.getMessage() for r in seen] == ["Unexpected exception during heartbeat. "
                                              "Closing worker."]


def test_the_local_clusters_workers_drop_the_heartbeat_race_once():
    import logging
    from baxter_nash.diagrams.campaign.run import HeartbeatRace, dask_client
    with dask_client(1) as client:
        seen = client.run(lambda: sum(isinstance(f, HeartbeatRace) for f in
                                      logging.getLogger("distributed.worker").filters))
    assert list(seen.values()) == [1]


def test_a_run_ratio_is_paired_by_round_and_the_targets_take_the_paired_figures():
    """By hand: the run took 1.0, 2.0 and 1.1 s in three rounds whose C++ loop took 0.9,
    1.8 and 1.1 s: paired 0.9, 0.9 and 1.0, median 0.9, where the minimums give
    0.9 / 1.0. The targets take the paired run ratio and the campaigns' drift-free
    figures, the worst over the run lengths; the minimums' and brackets' beside them."""
    from baxter_nash.diagrams.studies.performance import (headline_figures, headline_pairs,
                                                          paired_ratio, unpaired_figures)
    walls = {"run": [1.0, 2.0, 1.1], "cpp": [0.9, 1.8, 1.1]}
    assert paired_ratio(walls, "run", "cpp") == pytest.approx(0.9)
    lengths = {"2 s": {"overhead_fraction_of_bare_run_paired": 0.08,
                       "parallel_efficiency_paired": 0.93,
                       "overhead_fraction_of_bare_run": 0.2, "parallel_efficiency": 0.8},
               "8 s": {"overhead_fraction_of_bare_run_paired": 0.03,
                       "parallel_efficiency_paired": 0.91,
                       "overhead_fraction_of_bare_run": -0.05, "parallel_efficiency": 0.99}}
    result = {"rtf_ratio_nash_over_cpp_paired": {"ideal_run": 0.97, "beside_run": 0.92},
              "rtf_ratio_nash_over_cpp": {"ideal_run": 0.85, "beside_run": 0.99},
              "nash_solve": {"ratio": 2.5, "under_two_busy_processes":
                             {"as_solved": {"max_ms": 5.0}}},
              "contact_main_job": {"real_time_factor": 4.2},
              "campaign": {"by_run_length": lengths}}
    h = headline_figures(result)
    assert (h["run_over_simplest_cpp"], h["campaign_overhead_fraction_of_bare_run"],
            h["campaign_parallel_efficiency_two_workers"]) == (0.92, 0.08, 0.91)
    u = unpaired_figures(result)
    assert (u["run_over_simplest_cpp"], u["campaign_overhead_fraction_of_bare_run"],
            u["campaign_parallel_efficiency_two_workers"]) == (0.85, 0.2, 0.8)
    lengths["2 s"].update(paired_overhead="o2", paired_parallel_efficiency="e2")
    lengths["8 s"].update(paired_overhead="o8", paired_parallel_efficiency="e8")
    result["rtf_ratio_nash_over_cpp_pairs"] = {"ideal_run": "r", "beside_run": None}
    assert headline_pairs(result) == {"run_over_simplest_cpp": ["r"],
                                      "campaign_overhead_fraction_of_bare_run": ["o2", "o8"],
                                      "campaign_parallel_efficiency_two_workers": ["e2", "e8"]}


def test_pairs_are_timed_in_turn():
    from baxter_nash.diagrams.studies.pairs import in_turn
    calls = []
    first, second = (lambda: calls.append("a") or 1), (lambda: calls.append("b") or 2)
    assert in_turn(0, first, second) == (1, 2) and in_turn(1, first, second) == (1, 2)
    assert calls == ["a", "b", "b", "a"]


def test_paired_overheads_and_efficiencies_take_their_sides_in_abba_order():
    """By hand: a bare side of 1.0 s a task and a campaign of 1.1 s a task whose tasks
    take 1.05 s each give an overhead of 0.1 and an in-run ratio of 1.05 in every pair;
    campaigns of 2.0 s on one worker and 1.25 s on two an efficiency of 0.8. The sides
    are called bare, campaign, campaign, bare, then the reverse."""
    from baxter_nash.diagrams.studies.pairs import paired_efficiency_of, paired_overhead_of
    calls = []
    bare = lambda: calls.append("b") or 1.0
    campaign = lambda name: calls.append("c") or (1.1, 1.05)
    f = paired_overhead_of(bare, campaign, pairs=2)
    assert calls == list("bccbcbbc")
    assert f["median"] == pytest.approx(0.1) and f["pairs"] == 2
    assert f["in_campaign_run_over_bare_run"]["median"] == pytest.approx(1.05)
    order = []
    g = paired_efficiency_of(lambda w, name: order.append(w) or {1: 2.0, 2: 1.25}[w], pairs=2)
    assert order == [1, 2, 2, 1, 2, 1, 1, 2] and g["median"] == pytest.approx(0.8)


def test_the_dask_reference_task_takes_the_time_it_was_calibrated_for():
    """The reference task, calibrated for 30 ms, takes 30 ms by the wall clock (within a
    factor of two: another test may share the cores), and returns a row of the width
    asked, with its own time as a run's row has it."""
    from baxter_nash.diagrams.studies.dask_reference import iterations_for, python_work
    row = python_work(iterations_for(0.03), 120)
    assert len(row) == 120 and 0.015 < row["wall_time_s"] < 0.06


def test_the_dask_reference_lies_beside_the_campaigns_figures():
    """By hand: a paired overhead of 0.15 against a reference task's 0.07 lies 0.08 over
    it, an efficiency of 0.85 against the reference's 0.9 lies 0.05 under it; the
    benchmark's summary sets them side by side for each run length that measured it."""
    from baxter_nash.diagrams.studies.campaign_bench import drift_free
    from baxter_nash.diagrams.studies.performance import beside_dask_reference
    reference = {"overhead": {"median": 0.07}, "efficiency": {"median": 0.9}}
    f = drift_free({"one_worker_over_its_runs": 1.1}, {"median": 1.0}, {"median": 1.0},
                   {"median": 0.15}, {"median": 0.85}, reference)
    assert f["overhead_over_dask_reference"] == pytest.approx(0.08)
    assert f["efficiency_under_dask_reference"] == pytest.approx(0.05)
    campaign = {"by_run_length": {"2 s": f, "4 s": {"overhead_fraction_of_bare_run_paired": 0.1}}}
    assert beside_dask_reference(campaign) == {"2 s": {
        "overhead_fraction_of_bare_run_paired": 0.15,
        "overhead_fraction_of_bare_run_dask_reference": 0.07,
        "parallel_efficiency_paired": 0.85, "parallel_efficiency_dask_reference": 0.9}}
    assert beside_dask_reference(None) == {}


def test_the_dask_reference_gives_an_overhead():
    """Two tasks of 20 ms (40 ms a campaign) beside Dask's start and end of 10 to 40 ms:
    a campaign takes longer a task than its tasks' own time inside it, pair by pair, so
    its overhead stays above its tasks' in-worker ratio less 1 (the drift of this
    machine's speed can put either side first; it once gave an overhead quartile of
    -0.02 where the tasks inside ran at 0.85 times bare). A task inside the worker takes
    about its bare time (within the drift's 1.5 times), and above 3 the tasks did not
    run at once with their submission."""
    from baxter_nash.diagrams.studies.dask_reference import iterations_for, reference_overhead
    f = reference_overhead(iterations_for(0.02), 50, tasks=2, pairs=2)
    inside = f["in_campaign_run_over_bare_run"]["median"]
    assert 0.5 < inside < 1.0 + f["median"] and f["quartiles"][1] < 3.0


@pytest.mark.wallclock     # two workers need both cores
def test_the_dask_reference_gives_an_efficiency():
    """Sixteen tasks of 80 ms: 1.3 s a campaign on one worker, about 0.75 s on two with
    Dask's start, end and dispatch and the client's CPU a task (campaign.tasks), an
    efficiency of about 0.85, where two workers no faster than one give 0.5. First
    quartiles of 0.75 to 0.87 in four runs (2026-12-22, 15:05 UTC). (Tasks of 40 ms, where
    the client's 5 to 7 ms a task weigh twice as much, gave 0.62 to 0.84 then and 0.59 in
    one CI run; four tasks of 20 ms, 0.59 in another.)"""
    from baxter_nash.diagrams.studies.dask_reference import iterations_for, reference_efficiency
    def measure():
        f = reference_efficiency(iterations_for(0.08), 50, tasks=16, pairs=2)
        assert f["quartiles"][0] <= f["quartiles"][1] < 1.3
        return f["quartiles"][0]
    assert_parallel(measure, 0.6)


@pytest.mark.parametrize("script, args, message", [
    ("bench_campaign.py", ["--pairs", "1"], "--pairs: 1 is invalid; give at least 2"),
    ("bench_campaign.py", ["--reference-pairs", "1"],
     "--reference-pairs: 1 is invalid; give 0 (none) or at least 2"),
    ("bench_simulation.py", ["--campaign-pairs", "1"],
     "--campaign-pairs: 1 is invalid; give at least 2"),
    ("bench_campaign.py", ["--runs", "1"], "--runs: 1 is invalid; give at least 2"),
    ("bench_simulation.py", ["--campaign-runs", "1"],
     "--campaign-runs: 1 is invalid; give 0 or at least 2")])
def test_the_benchmarks_refuse_bad_counts_in_one_line_before_any_work(
        script, args, message, tmp_path):
    """One pair has no quartiles: once, --reference-pairs 1 failed only after the whole
    benchmark had run."""
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "bench.json"
    done = subprocess.run([sys.executable, str(root / "scripts" / script), *args,
                           "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.strip().splitlines()[-1].endswith(message)
    assert not out.exists()


@pytest.mark.parametrize("name, kwargs, message", [
    ("bench_campaign", {"pairs": 1}, "pairs: 1 is invalid; give at least 2"),
    ("bench_campaign", {"reference_pairs": 1}, "reference_pairs: 1 is invalid; give 0 (none)"),
    ("bench_campaign", {"runs": 1}, "runs: 1 is invalid; give at least 2"),
    ("benchmark", {"ideal": None, "twin": None, "campaign_pairs": 1},
     "campaign_pairs: 1 is invalid; give at least 2"),
    ("benchmark", {"ideal": None, "twin": None, "campaign_runs": 1},
     "campaign_runs: 1 is invalid; give 0 or at least 2"),
    ("benchmark", {"ideal": None, "twin": None, "repetitions": 0},
     "repetitions: 0 is invalid; give at least 1"),
    ("paired_figures", {"ratios": [1.1]}, "ratios (pairs): 1 is invalid")])
def test_the_benchmark_functions_refuse_bad_counts_before_any_work(name, kwargs, message):
    """A library caller gets the scripts' one line too, naming the keyword, before any
    run (`None` scenarios would fail at once if any work began), where one pair once
    reached `statistics.quantiles` only after the whole benchmark."""
    from baxter_nash.diagrams.studies import campaign_bench, pairs, performance
    call = {"bench_campaign": campaign_bench.bench_campaign,
            "benchmark": performance.benchmark, "paired_figures": pairs.paired_figures}[name]
    with pytest.raises(ValueError) as bad:
        call(**kwargs)
    assert str(bad.value).startswith(message)
