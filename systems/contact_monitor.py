"""What the contact world's metrics need from every contact step: the deepest finger
penetration and the first time the block touched the obstacle."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

NEVER = -1.0


class ContactMonitor(LeafSystem):
    """Input `contact_results`; state (and output `record`) [deepest finger penetration
    (m), first block-obstacle contact time (s, -1: never), deepest penetration of any
    contact (m)], updated every `period`."""

    def __init__(self, fingers, block, obstacle, period):
        super().__init__()
        self.fingers = set(int(b) for b in fingers)
        self.block, self.obstacle = int(block), int(obstacle)
        self.contact_results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        index = self.DeclareDiscreteState(BasicVector([0.0, NEVER, 0.0]))
        self.record = self.DeclareStateOutputPort("record", index)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self.Update)

    def Update(self, context, discrete_state):
        finger, touched, deepest = context.get_discrete_state(0).get_value()
        results = self.contact_results.Eval(context)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = {int(info.bodyA_index()), int(info.bodyB_index())}
            depth = float(info.point_pair().depth)
            deepest = max(deepest, depth)
            if pair & self.fingers:
                finger = max(finger, depth)
            if pair == {self.block, self.obstacle} and touched == NEVER:
                touched = float(context.get_time())
        discrete_state.get_mutable_vector(0).SetFromVector(np.array([finger, touched, deepest]))
