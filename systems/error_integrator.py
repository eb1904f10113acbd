"""The integral of the position error, z = int e1 dt, with anti-windup (NashIntegral).

Conditional integration: joint k stops integrating while its torque is at its effort
limit and e1_k would push it further (e1_k tau_k > 0: a positive error asks for more
positive torque), so that a saturated arm does not store a correction it cannot apply.
Continuous (z' = e1) for a continuous controller, or z_(k+1) = z_k + h e1_k when the
controller is sampled every h.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("ErrorIntegrator_", T_list=[float, AutoDiffXd])
def ErrorIntegrator_(T):

    class Impl(LeafSystem_[T]):
        """Inputs `e1` and `torque` (what the joints will be asked for); state and output `z`."""

        def _construct(self, effort_limits, period=0.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.effort_limits = np.array(effort_limits, dtype=float)
            self.period = float(period)
            n = self.effort_limits.size
            self.e1 = self.DeclareVectorInputPort("e1", n)
            self.torque = self.DeclareVectorInputPort("torque", n)
            if self.period:
                index = self.DeclareDiscreteState(n)
                self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self.Update)
                self.z = self.DeclareStateOutputPort("z", index)
            else:
                index = self.DeclareContinuousState(n)
                self.z = self.DeclareStateOutputPort("z", index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.effort_limits, other.period, converter=converter)

        def _rate(self, context):
            e1 = self.e1.Eval(context)
            tau = self.torque.Eval(context)
            if T == float:
                held = (np.abs(tau) >= self.effort_limits) & (e1 * tau > 0)
                return np.where(held, 0.0, e1)
            value = lambda x: x.value()     # noqa: E731
            held = [abs(value(tau[k])) >= self.effort_limits[k] and value(e1[k]) * value(tau[k]) > 0
                    for k in range(e1.size)]
            return np.array([0.0 * e1[k] if held[k] else e1[k] for k in range(e1.size)])

        def DoCalcTimeDerivatives(self, context, derivatives):
            if not self.period:                 # (a sampled integrator has no x')
                derivatives.get_mutable_vector().SetFromVector(self._rate(context))

        def Update(self, context, discrete_state):
            z = context.get_discrete_state(0).CopyToVector()
            discrete_state.get_mutable_vector(0).SetFromVector(z + self.period * self._rate(context))

    return Impl


ErrorIntegrator = ErrorIntegrator_[None]
