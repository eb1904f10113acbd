"""Pairs that take this machine's drift out of a comparison (its speed moves by up to 1.5
times within a minute): the two sides run back to back, their order swapped from pair to
pair, and each figure is the median of the pairs' ratios. One implementation for every
kind of task the campaign benchmark compares: the project's campaigns against bare
`simulate` calls (campaign_bench) and Dask's own cost for a reference task of plain
Python work of the same length (dask_reference). The cluster-level pairs
(`paired_overhead_on_one_worker`, `paired_efficiency_on_two_workers`) start the local
cluster and hold a campaign to one of its workers, or leave it free on both, for both
kinds."""

import math
import statistics
import time


def in_turn(k, first, second):
    """(first(), second()), called in that order for an even pair index k and in the
    other order for an odd one, so that a steady drift favours neither."""
    if k % 2:
        b = second()
        return first(), b
    return first(), second()


def abba(p, a, b):
    """Pair p's order, a b b a, or b a a b for an odd p: a steady drift cancels in each
    pair, and a drift's curvature over the pairs."""
    return (a, b, b, a) if p % 2 == 0 else (b, a, a, b)


CONFIDENCE = 0.9    # the median intervals' least confidence, where the pairs allow it


def flag(keyword):
    """A keyword's command-line spelling (`reference_pairs` -> `--reference-pairs`), as
    the benchmark scripts name it in their one-line refusals."""
    return "--" + keyword.replace("_", "-")


def require_pairs(name, n, none=False):
    """Refuse, in one line that names the parameter `name`, a count of pairs no figure can
    come from: fewer than two (a median interval needs two pairs), where `none` lets 0
    skip the pairs instead. Called before any work starts, by the benchmarks and their
    scripts alike."""
    if n >= 2 or (none and n == 0):
        return
    fix = "give 0 (none) or at least 2" if none else "give at least 2"
    raise ValueError(f"{name}: {n} is invalid; {fix}")


def paired_figures(ratios):
    """The median of paired ratios, its quartiles, the number of pairs, the ratios, and
    an interval that holds the median of what the pairs sample (`median_interval`)."""
    require_pairs("ratios (pairs)", len(ratios))
    q1, median, q3 = statistics.quantiles(ratios, n=4, method="inclusive")
    interval, confidence = median_interval(ratios)
    return {"median": median, "quartiles": [q1, q3], "pairs": len(ratios),
            "median_interval": interval, "median_interval_confidence": confidence,
            "ratios": list(ratios)}


def median_interval(ratios, level=CONFIDENCE):
    """([k-th smallest, k-th largest ratio], its confidence): the narrowest such interval
    whose confidence (`interval_confidence`) is at least `level`, or the ratios' whole
    range (k = 1) where none is; distribution-free, for independent pairs."""
    xs, n, k = sorted(ratios), len(ratios), 1
    while 2 * (k + 1) <= n + 1 and interval_confidence(n, k + 1) >= level:
        k += 1
    return [xs[k - 1], xs[n - k]], interval_confidence(n, k)


def interval_confidence(n, k):
    """The probability that the k-th smallest and k-th largest of n independent draws of a
    continuous distribution hold its median between them: fewer than k of the n fall
    below it, or fewer than k above, with probability 2 P(Binomial(n, 1/2) < k) each way,
    whatever the distribution (0.875 for k = 1 of 4, 0.93 for k = 2 of 8)."""
    return 1.0 - 2.0 * sum(math.comb(n, i) for i in range(k)) / 2.0 ** n


def settled(holds, kind, bound, figures):
    """Whether pairs settle a target's verdict: for a target that holds, every figure's
    median interval lies on the bound's good side; for one that misses, some figure's
    whole interval lies beyond it (`paired_figures`; kind "at least" or "at most")."""
    beyond = (lambda lo, hi: hi < bound) if kind == "at least" else (lambda lo, hi: lo > bound)
    within = (lambda lo, hi: lo >= bound) if kind == "at least" else (lambda lo, hi: hi <= bound)
    test = within if holds else beyond
    found = [test(*f["median_interval"]) for f in figures]
    return all(found) if holds else any(found)


def paired_overhead_of(bare, campaign, pairs):
    """A campaign's per-run overhead against the same tasks run bare, in pairs (bare,
    campaign, campaign, bare, then the reverse): each pair's overhead is its campaigns'
    mean wall time a task over its bare side's, less 1 (`paired_figures`), and beside it
    the campaigns' tasks' own time over the bare side's (`in_campaign_run_over_bare_run`).
    bare(): seconds a task; campaign(name): (seconds a task, the tasks' mean own time),
    `name` unique to the call."""
    overheads, in_runs = [], []
    for p in range(pairs):
        times = {"bare": [], "campaign": [], "in_run": []}
        for k, kind in enumerate(abba(p, "bare", "campaign")):
            if kind == "bare":
                times[kind].append(bare())
                continue
            per_task, in_run = campaign(f"{p}_{k}")
            times[kind].append(per_task)
            times["in_run"].append(in_run)
        base = statistics.mean(times["bare"])
        overheads.append(statistics.mean(times["campaign"]) / base - 1.0)
        in_runs.append(statistics.mean(times["in_run"]) / base)
    return {**paired_figures(overheads), "in_campaign_run_over_bare_run": paired_figures(in_runs)}


def paired_efficiency_of(campaign_on, pairs):
    """Two workers' parallel efficiency, in pairs of campaigns on one worker and on two (1
    2 2 1, then 2 1 1 2): each pair's efficiency is the mean wall time of its one-worker
    campaigns over twice that of its two-worker ones (`paired_figures`).
    campaign_on(workers, name): a campaign's wall time on that many workers."""
    efficiencies = []
    for p in range(pairs):
        walls = {1: [], 2: []}
        for k, w in enumerate(abba(p, 1, 2)):
            walls[w].append(campaign_on(w, f"{p}_{k}"))
        efficiencies.append(statistics.mean(walls[1]) / (2 * statistics.mean(walls[2])))
    return paired_figures(efficiencies)


def paired_overhead_on_one_worker(bare, campaign, pairs, warm=None):
    """`paired_overhead_of` on a new one-worker local cluster. campaign(client, name):
    (seconds a task, the tasks' mean own time); warm(client), if given, runs once first."""
    from baxter_nash.diagrams.campaign.run import dask_client
    with dask_client(1) as client:
        if warm is not None:
            warm(client)
        return paired_overhead_of(bare, lambda name: campaign(client, name), pairs)


def paired_efficiency_on_two_workers(campaign, pairs, warm=None):
    """`paired_efficiency_of` on a new two-worker local cluster: campaign(client, name)
    runs one campaign, timed here, held to the first worker (dask.annotate) or left free
    on both; warm(client), if given, runs once first.

    The two-worker campaign carries no restriction, as a real campaign runs. Tasks held to
    both workers are never queued on the scheduler (Dask's `is_rootish`) and take its path
    for restricted tasks: against free ones, interleaved round by round, 16 runs of 2 and
    4 s a campaign (2026-12-24, 12:57 to 13:06 UTC), they were slower in 50 of 72 rounds
    and fell below an efficiency of 0.85 in 6 of 60 rounds, the free ones once (README,
    Performance)."""
    import contextlib
    import dask
    from baxter_nash.diagrams.campaign.run import dask_client
    with dask_client(2) as client:
        first = sorted(client.scheduler_info()["workers"])[:1]
        if warm is not None:
            warm(client)

        def on(w, name):
            held = dask.annotate(workers=first) if w == 1 else contextlib.nullcontext()
            with held:
                start = time.perf_counter()
                campaign(client, f"{name}_{w}")
                return time.perf_counter() - start
        return paired_efficiency_of(on, pairs)
