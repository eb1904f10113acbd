"""Each player's running cost integrated as state: J_i(t) of spec eqs. (13)-(14)."""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("GameCost_", T_list=[float, AutoDiffXd])
def GameCost_(T):

    class Impl(LeafSystem_[T]):
        """Inputs `e`, `u0` ... `u{N-1}`; state and output `J` (one entry per player).

        dJ_i/dt = 1/2 (e' Q_i e + sum_j u_j' R_ij u_j),  J_i(0) = 0.
        """

        def _construct(self, Q, R, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.Q = [np.array(q, dtype=float) for q in Q]
            self.R = [[np.array(r, dtype=float) for r in row] for row in R]
            N = len(self.Q)
            self.e = self.DeclareVectorInputPort("e", self.Q[0].shape[0])
            self.u = [self.DeclareVectorInputPort(f"u{j}", self.R[0][j].shape[0])
                      for j in range(N)]
            self._Q_stack = np.array(self.Q)                              # (N, n, n)
            self._R_stack = [np.array([self.R[i][j] for i in range(N)]) for j in range(N)]
            index = self.DeclareContinuousState(N)
            self.J = self.DeclareStateOutputPort("J", index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.Q, other.R, converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            e = self.e.Eval(context)
            rates = (self._Q_stack @ e) @ e
            for port, Rj in zip(self.u, self._R_stack):
                uj = port.Eval(context)
                rates = rates + (Rj @ uj) @ uj
            derivatives.get_mutable_vector().SetFromVector(0.5 * rates)

    return Impl


GameCost = GameCost_[None]
