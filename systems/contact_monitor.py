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
        self.block, self.obstacle = int(block), int(obstacle)
        self.contact_results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        index = self.DeclareDiscreteState(BasicVector([0.0, NEVER, 0.0]))
        self.record = self.DeclareStateOutputPort("record", index)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self.Update)

    def Update(self, context, discrete_state):
        record = discrete_state.get_mutable_vector(0).get_mutable_value()
        record[:] = context.get_discrete_state(0).get_value()
        results = self.contact_results.Eval(context)
        fingers, obstacle_pair = self.fingers, {self.block, self.obstacle}
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            depth = info.point_pair().depth
            a, b = int(info.bodyA_index()), int(info.bodyB_index())
            if depth > record[2]:
                record[2] = depth
            if (a in fingers or b in fingers) and depth > record[0]:
                record[0] = depth
            if record[1] == NEVER and {a, b} == obstacle_pair:
                record[1] = context.get_time()
