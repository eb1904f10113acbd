"""A feedback Nash player: u_i = -K_i e, with K_i constant or K_i(t) (spec eqs. (33)-(34)).

The constant-gain player is Drake's MatrixGain(-K_i) (no Python per evaluation); the
finite-horizon player, whose K_i(t) comes from the coupled DREs, is a LeafSystem.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.primitives import MatrixGain
from pydrake.systems.scalar_conversion import TemplateSystem


class NashPlayer(MatrixGain):
    """Input `e`; output `u` = -K e, K the player's Nash gain R_ii^-1 B_i' P_i."""

    def __init__(self, K):
        self.K = np.array(K, dtype=float)
        MatrixGain.__init__(self, -self.K)
        self.e = self.get_input_port()
        self.u = self.get_output_port()


@TemplateSystem.define("ScheduledNashPlayer_", T_list=[float, AutoDiffXd])
def ScheduledNashPlayer_(T):

    class Impl(LeafSystem_[T]):
        """Input `e`; output `u` = -K(t) e, `gain` a callable t -> K_i(t)."""

        def _construct(self, gain, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.gain = gain
            K = np.asarray(gain(0.0), dtype=float)
            self.e = self.DeclareVectorInputPort("e", K.shape[1])
            self.u = self.DeclareVectorOutputPort("u", K.shape[0], self.CalcU)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.gain, converter=converter)

        def CalcU(self, context, output):
            t = context.get_time()
            K = self.gain(t.value() if T == AutoDiffXd else t)
            output.SetFromVector(-(K @ self.e.Eval(context)))

    return Impl


ScheduledNashPlayer = ScheduledNashPlayer_[None]
