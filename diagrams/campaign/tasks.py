"""How a campaign's runs are grouped into Dask tasks.

Dask costs the client's process (where a LocalCluster's scheduler runs) about 5 to 7 ms
of CPU a task, whatever the task does: measured with a task of 70 ms of plain Python
work returning a 69-number row, submitted and gathered as a campaign does. On two
workers sharing two cores that CPU is taken from the workers: sixteen 2 s runs of the
default scenario (about 70 ms each), one run a task, kept 15 % of a core busy in the
client's process. One and four runs a task interleaved, eight pairs: parallel efficiency
0.861 against 0.922, the client's CPU 6.8 against 3.0 ms a run (README, Performance).

So runs are grouped, up to TASK_SIMULATED_S of simulation a task: the run length at
which one run a task already met the campaign targets (the benchmark's 8 s runs). Runs
that long or longer stay one a task, as the 24 s runs of every shipped campaign do.
There are at least two tasks for each worker thread, and their number is a multiple of
the threads, so that the threads share the runs evenly; the groups' sizes differ by one
run at most. A killed campaign loses the runs of its tasks in flight.
"""

import math

TASK_SIMULATED_S = 8.0


def runs_per_task(longest_duration_s):
    """How many runs of up to `longest_duration_s` make a task's TASK_SIMULATED_S."""
    return max(1, math.floor(TASK_SIMULATED_S / longest_duration_s))


def task_count(runs, longest_duration_s, threads):
    """How many tasks `runs` runs make on `threads` worker threads (see the module)."""
    per_task = runs_per_task(longest_duration_s)
    tasks = threads * math.ceil(math.ceil(runs / per_task) / threads)
    return min(runs, max(tasks, 2 * threads))


def group(items, durations, threads):
    """`items` (in order) in consecutive groups, one a task: [[item, ...], ...]."""
    if not items:
        return []
    n = task_count(len(items), max(durations), threads)
    size, extra = divmod(len(items), n)
    bounds = [k * size + min(k, extra) for k in range(n + 1)]
    return [items[a:b] for a, b in zip(bounds, bounds[1:])]
