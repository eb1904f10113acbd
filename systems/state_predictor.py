"""Latency compensation: the state at the time a command will act, from the commands in flight.

A measurement is `age` old when a control tick uses it, and the tick's command acts
`latency` after the tick. The commands issued over the last m = (age + latency) / h ticks
act exactly over that gap; with an exact computed-torque law each one is the arm's
acceleration over its period, so the double integrator
    q <- q + v h + a h^2 / 2,  v <- v + a h      (a held over each period h)
carries the measured state to the state at which the new command acts.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class StatePredictor(LeafSystem):
    """Inputs `measured_state` [q; v] and `acceleration` (the command of this tick);
    output `predicted_state`. Stores the last `steps` accelerations (updated every
    `period`); the output reads the measurement and the store only, so the loop through
    the controller has no algebraic cycle."""

    def __init__(self, n, period, steps):
        super().__init__()
        self.n, self.period, self.steps = int(n), float(period), int(steps)
        self.measured_state = self.DeclareVectorInputPort("measured_state", 2 * n)
        self.acceleration = self.DeclareVectorInputPort("acceleration", n)
        self._queue = self.DeclareDiscreteState(BasicVector(np.zeros(self.steps * n)))
        self.predicted_state = self.DeclareVectorOutputPort(
            "predicted_state", 2 * n, self.CalcPredictedState,
            prerequisites_of_calc={self.input_port_ticket(self.measured_state.get_index()),
                                   self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self.Enqueue)

    def CalcPredictedState(self, context, output):
        x = self.measured_state.Eval(context)
        q, v = x[:self.n].copy(), x[self.n:].copy()
        h = self.period
        queue = context.get_discrete_state(self._queue).get_value().reshape(self.steps, self.n)
        for a in queue:                       # oldest first
            q += v * h + 0.5 * h * h * a
            v += a * h
        output.SetFromVector(np.concatenate([q, v]))

    def Enqueue(self, context, discrete_state):
        queue = context.get_discrete_state(self._queue).get_value()
        newest = self.acceleration.Eval(context)
        discrete_state.get_mutable_vector(self._queue).SetFromVector(
            np.concatenate([queue[self.n:], newest]))
