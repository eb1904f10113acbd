"""What the contact world's metrics need from every contact step: the deepest finger
penetration and the first time the block touched the obstacle."""

from __future__ import annotations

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
        self.obstacle_pair = {int(block), int(obstacle)}
        self.contact_results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        index = self.DeclareDiscreteState(BasicVector([0.0, NEVER, 0.0]))
        self.record = self.DeclareStateOutputPort("record", index)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self.Update)

    def Update(self, context, discrete_state):
        """Drake fills `discrete_state` with the current record before the update, so it
        is written only when a value changes."""
        record = context.get_discrete_state(0).get_value().tolist()
        finger, first, deepest = record
        results = self.contact_results.EvalAbstract(context).get_value()
        pair = results.point_pair_contact_info
        for i in range(results.num_point_pair_contacts()):
            info = pair(i)
            depth = info.point_pair().depth
            if depth > deepest:
                deepest = depth
            if depth <= finger and first != NEVER:
                continue                  # the bodies cannot change the record
            a = int(info.bodyA_index())
            if a in self.fingers:
                finger = max(finger, depth)
                continue
            b = int(info.bodyB_index())
            if b in self.fingers:
                finger = max(finger, depth)
            elif first == NEVER and {a, b} == self.obstacle_pair:
                first = context.get_time()
        updated = [finger, first, deepest]
        if updated != record:
            discrete_state.set_value(0, updated)
