"""A signal switched on or off by a scalar: y = s u (the robot's gravity compensation,
off while the controller suppresses it)."""

from pydrake.systems.framework import LeafSystem


class Gate(LeafSystem):
    """Inputs `signal` (n) and `gate` (1); output `gated` = gate * signal."""

    def __init__(self, n):
        LeafSystem.__init__(self)
        self.signal = self.DeclareVectorInputPort("signal", n)
        self.gate = self.DeclareVectorInputPort("gate", 1)
        self.DeclareVectorOutputPort("gated", n, self.CalcGated)

    def CalcGated(self, context, output):
        output.SetFromVector(self.gate.Eval(context)[0] * self.signal.Eval(context))
