"""Joint backlash seen by the sensors: a dead band (play) between the link and its encoder.

The sensed position follows the link only once the link has crossed the play: with
half-width b, y = clamp(y_prev, q - b, q + b) (the play, or backlash, operator). Baxter's
joint sensors are not documented to sit on either side of the gears; modelling the
play on the sensed position is what turns it into the tracking errors that "do not
converge" (the paper's words) under position feedback, without a motor-side state.

The output is a direct function of q and the stored position, and the store is updated
at every `period`, so the output is exact at every sample whatever order Drake
updates the discrete states of an instant in.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class Backlash(LeafSystem):
    """Input `position` q; output `sensed_position` y (the play operator, half-width b)."""

    def __init__(self, half_width, period, initial_position):
        super().__init__()
        self.half_width = np.array(half_width, dtype=float)
        n = self.half_width.size
        self.position = self.DeclareVectorInputPort("position", n)
        self._store = self.DeclareDiscreteState(BasicVector(np.asarray(initial_position,
                                                                       dtype=float)))
        self.sensed_position = self.DeclareVectorOutputPort(
            "sensed_position", n, self.CalcSensedPosition,
            prerequisites_of_calc={self.input_port_ticket(self.position.get_index()),
                                   self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self.UpdateStore)

    def _played(self, context):
        q = self.position.Eval(context)
        stored = context.get_discrete_state(self._store).get_value()
        return np.clip(stored, q - self.half_width, q + self.half_width)

    def CalcSensedPosition(self, context, output):
        output.SetFromVector(self._played(context))

    def UpdateStore(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._store).SetFromVector(self._played(context))
