"""The loop's timing in wall-clock time, from a WallClock logged every control period.

Drake's real-time simulator computes each step as soon as the previous one is done and
then waits until the wall clock reaches the step's time, so the work of the control tick
at t_k (its updates at t_(k-1) done, its command published at t_k) happens in the period
before t_k is due; the WallClock's log sample at t_k is when that work ended. Per tick:
  compute time  from when the tick's work could start (the previous tick due, or its
                work done, whichever is later) to its end;
  period        between the ends of successive ticks (jitter: its departure from h);
  miss          the tick's work ended after the tick was due (the loop fell behind).
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.primitives import LogVectorOutput

from baxter_nash.systems import WallClock


def add_wall_clock(builder, period):
    """A WallClock logged every period; returns the logger."""
    clock = builder.AddNamedSystem("wall_clock", WallClock())
    logger = LogVectorOutput(clock.GetOutputPort("wall"), builder, period)
    logger.set_name("log_wall_clock")
    return logger


class LoopClock:
    """The run's pacing: the wall time (perf_counter) at which simulated time t0 was due,
    and the WallClock's log."""

    def __init__(self, t0, wall0):
        self.t0, self.wall0 = float(t0), float(wall0)
        self.t = np.zeros(0)
        self.wall = np.zeros(0)
        self.offset = time.time() - time.perf_counter()     # epoch time = perf + offset

    def epoch_time(self, t):
        """The wall-clock time (s since the epoch) at which simulated times t were
        computed: the WallClock's log, or where it has too few samples, when they were
        due."""
        if self.t.size < 2:
            return self.wall0 + (np.asarray(t) - self.t0) + self.offset
        return np.interp(t, self.t, self.wall) + self.offset

    def read(self, logger, context):
        log = logger.FindLog(context)
        self.t, self.wall = log.sample_times(), log.data()[0]

    def ticks(self, period):
        """(tick times, wall time each tick's work ended, wall time it was due)."""
        keep = self.t > self.t0 + 1e-9
        t, end = self.t[keep], self.wall[keep]
        return t, end, self.wall0 + (t - self.t0)


def timing_stats(clock, period, skip_s=0.5):
    """The loop's compute time, period jitter and misses (ms and per 10^4 ticks), after
    the first skip_s (start-up)."""
    t, end, due = clock.ticks(period)
    if t.size < 3:
        return None
    start = np.maximum(end[:-1], due[:-1])
    compute = end[1:] - start
    periods = np.diff(end)
    keep = (t[1:] - t[0]) >= skip_s
    if not keep.any():
        return None
    compute, periods, late = compute[keep], periods[keep], (end[1:] > due[1:])[keep]
    ms = lambda x: 1e3 * float(x)   # noqa: E731
    return dict(
        ticks=int(compute.size), period_ms=ms(period),
        compute_ms=dict(p50=ms(np.percentile(compute, 50)), p99=ms(np.percentile(compute, 99)),
                        max=ms(compute.max())),
        period_jitter_ms=dict(std=ms(np.std(periods - period)),
                              p99=ms(np.percentile(np.abs(periods - period), 99)),
                              max=ms(np.max(np.abs(periods - period)))),
        misses=int(late.sum()), misses_per_10k=1e4 * float(late.mean()))
