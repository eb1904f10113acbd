"""Tracking errors e1 = q_des - q and e2 = e1' + alpha e1 (spec eqs. (2)-(3))."""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("TrackingError_", T_list=[float, AutoDiffXd])
def TrackingError_(T):

    class Impl(LeafSystem_[T]):
        """Inputs `state` = [q; v], `q_desired`, `v_desired`; output `e` = [e1; e2]."""

        def _construct(self, alpha, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.alpha = np.array(alpha, dtype=float)
            n = self.alpha.shape[0]
            self.n = n
            self.state = self.DeclareVectorInputPort("state", 2 * n)
            self.q_desired = self.DeclareVectorInputPort("q_desired", n)
            self.v_desired = self.DeclareVectorInputPort("v_desired", n)
            self.e = self.DeclareVectorOutputPort("e", 2 * n, self.CalcE)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.alpha, converter=converter)

        def CalcE(self, context, output):
            x = self.state.Eval(context)
            n = self.n
            e1 = self.q_desired.Eval(context) - x[:n]
            e1dot = self.v_desired.Eval(context) - x[n:]
            output.SetFromVector(np.concatenate([e1, e1dot + self.alpha @ e1]))

    return Impl


TrackingError = TrackingError_[None]
