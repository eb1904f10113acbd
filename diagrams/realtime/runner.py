"""Running the robot or the drive in wall-clock time (Simulator.set_target_realtime_rate(1)),
stoppable between 10 ms chunks (a signal sets the flag)."""

from __future__ import annotations

import signal
import time

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator

from baxter_nash.diagrams.realtime.timing import LoopClock

CHUNK_S = 0.01


class StopFlag:
    """Set by SIGINT or SIGTERM while installed (`with StopFlag() as stop`)."""

    def __init__(self):
        self.signal = None

    def __call__(self):
        return self.signal is not None

    def _set(self, signum, frame):
        self.signal = signal.Signals(signum).name

    def __enter__(self):
        self._previous = {s: signal.signal(s, self._set) for s in (signal.SIGINT,
                                                                    signal.SIGTERM)}
        return self

    def __exit__(self, *exc):
        for s, handler in self._previous.items():
            signal.signal(s, handler)


def make_simulator(loop, seed):
    """A Simulator of a robot or drive (`loop`), seeded, at its initial state."""
    sim = Simulator(loop.diagram)
    ctx = sim.get_mutable_context()
    loop.diagram.SetRandomContext(ctx, RandomGenerator(seed))
    loop.set_initial_state(ctx)
    return sim


def run_realtime(sim, loop, until, stop, every_chunk=None):
    """Advance in wall-clock time (Drake's pacing) to `until`, or until stop(), calling
    every_chunk(context) between chunks; the LoopClock, its log read."""
    ctx = sim.get_mutable_context()
    t0 = ctx.get_time()
    sim.Initialize()
    sim.set_target_realtime_rate(1.0)
    sim.ResetStatistics()
    clock = LoopClock(t0, time.perf_counter())
    t = t0
    while t < until - 1e-12 and not stop():
        t = min(t + CHUNK_S, until)
        sim.AdvanceTo(t)
        if every_chunk is not None:
            every_chunk(ctx)
    clock.read(loop.wall_clock, ctx)
    return clock
