"""A feedback Nash player: u_i = -K_i e, with K_i constant or K_i(t) (spec eqs. (33)-(34))."""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("NashPlayer_", T_list=[float, AutoDiffXd])
def NashPlayer_(T):

    class Impl(LeafSystem_[T]):
        """Input `e`; output `u`. `gain` is a matrix K_i or a callable t -> K_i(t)."""

        def _construct(self, gain, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.gain = gain
            K = gain(0.0) if callable(gain) else np.array(gain, dtype=float)
            self.K = None if callable(gain) else K
            self.e = self.DeclareVectorInputPort("e", K.shape[1])
            self.u = self.DeclareVectorOutputPort("u", K.shape[0], self.CalcU)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.gain, converter=converter)

        def CalcU(self, context, output):
            if self.K is not None:
                K = self.K
            else:
                t = context.get_time()
                K = self.gain(t.value() if T == AutoDiffXd else t)
            output.SetFromVector(-(K @ self.e.Eval(context)))

    return Impl


NashPlayer = NashPlayer_[None]
