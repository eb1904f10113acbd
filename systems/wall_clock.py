"""The wall clock as a sensor: output `wall` is time.perf_counter() when evaluated (s),
`epoch_time` time.time() less `epoch_age_s` (s since the epoch: a message's stamp, the
instant its data was read when that was `epoch_age_s` ago).

Logged every control period, it gives the wall time at which each tick's work ended
(Drake's loggers publish at the end of the step to their time): the loop's timing,
with one Python call per tick. Not a simulation quantity: it differs from run to run."""

import time

from pydrake.systems.framework import LeafSystem


class WallClock(LeafSystem):
    def __init__(self, epoch_age_s=0.0):
        LeafSystem.__init__(self)
        self.epoch_age_s = float(epoch_age_s)
        self.DeclareVectorOutputPort("wall", 1, self.CalcWall, {self.time_ticket()})
        self.DeclareVectorOutputPort("epoch_time", 1, self.CalcEpochTime, {self.time_ticket()})

    def CalcWall(self, context, output):
        output.SetAtIndex(0, time.perf_counter())

    def CalcEpochTime(self, context, output):
        output.SetAtIndex(0, time.time() - self.epoch_age_s)
