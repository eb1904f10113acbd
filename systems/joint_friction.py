"""Joint friction of the real arm, which Drake's joints do not model (the twin's actuators).

Acts on the plant's applied generalized force input: tau_f = -(f_c tanh(v / v_s) + b v)
per joint, a Coulomb friction smoothed over |v| < v_s plus viscous friction b v. The
smoothing makes the force differentiable (Linearize, implicit steps); below v_s it acts
as a steep viscous friction f_c / v_s, so the arm creeps instead of sticking.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


def friction_torque(coulomb, viscous, smoothing_speed, v):
    """tau_f = -(f_c tanh(v / v_s) + b v), per joint (any scalar type of v)."""
    return -(coulomb * np.tanh(v / smoothing_speed) + viscous * v)


@TemplateSystem.define("JointFriction_", T_list=[float, AutoDiffXd])
def JointFriction_(T):

    class Impl(LeafSystem_[T]):
        """Input `state` = [q; v]; output `generalized_force` = -(f_c tanh(v/v_s) + b v)."""

        def _construct(self, coulomb, viscous, smoothing_speed, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.coulomb = np.array(coulomb, dtype=float)
            self.viscous = np.array(viscous, dtype=float)
            self.smoothing_speed = float(smoothing_speed)
            n = self.coulomb.size
            self.n = n
            self.state = self.DeclareVectorInputPort("state", 2 * n)
            self.generalized_force = self.DeclareVectorOutputPort(
                "generalized_force", n, self.CalcGeneralizedForce,
                prerequisites_of_calc={self.input_port_ticket(self.state.get_index())})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.coulomb, other.viscous, other.smoothing_speed,
                            converter=converter)

        def CalcGeneralizedForce(self, context, output):
            v = self.state.Eval(context)[self.n:]
            output.SetFromVector(friction_torque(self.coulomb, self.viscous,
                                                 self.smoothing_speed, v))

    return Impl


JointFriction = JointFriction_[None]
