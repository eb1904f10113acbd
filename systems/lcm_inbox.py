"""An LCM subscription sampled at a period: the newest message, decoded into a vector,
taken into the discrete state at each tick.

Drake's LcmSubscriberSystem takes a message in the moment it arrives, with an
unrestricted update, which invalidates every cached computation of the diagram: at
1 kHz that doubles the robot's cost per tick. The inbox pumps the LCM (HandleSubscriptions)
and takes the newest message at its periodic update instead; what arrived during a
period is seen from the next tick. The received bytes wait in the inbox between ticks,
as they wait in Drake's subscriber between its events."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class LcmInbox(LeafSystem):
    """Output `message`: decode(bytes) of the newest message on `channel` (size values),
    zeros before the first one; updated every `period`."""

    def __init__(self, lcm, channel, decode, size, period):
        LeafSystem.__init__(self)
        self.lcm, self.decode, self.period = lcm, decode, float(period)
        self._newest = [None]
        lcm.Subscribe(channel, self._receive)
        self._state = self.DeclareDiscreteState(BasicVector(np.zeros(size)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self.Update)
        self.DeclareStateOutputPort("message", self._state)

    def _receive(self, data):
        self._newest[0] = data

    def set_message(self, context, data):
        """Start with this message (bytes) as received."""
        context.SetDiscreteState(self._state, self.decode(data))

    def Update(self, context, discrete_state):
        while self.lcm.HandleSubscriptions(0) > 0:     # one message a call: drain them all
            pass
        data, self._newest[0] = self._newest[0], None
        if data is not None:
            discrete_state.get_mutable_vector(self._state).SetFromVector(self.decode(data))
