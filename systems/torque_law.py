"""The Nash torque law tau = M (qdd_des - sum_i u_i) + C q' + g (spec eq. (8))."""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import MultibodyForces_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem


@TemplateSystem.define("NashTorqueLaw_", T_list=[float, AutoDiffXd])
def NashTorqueLaw_(T):

    class Impl(LeafSystem_[T]):
        """Inputs `state`, `vdot_desired`, `u0` ... `u{N-1}`; outputs `tau`, `saturated`.

        Computed on the controller's own plant (never the simulated one) as
        CalcInverseDynamics(q, v, vdot_des - sum_i u_i) with the plant's force elements
        (gravity and joint damping) as applied forces, i.e. the exact computed torque.
        effort_limit: None (ideal) or per-joint limits at which tau is clipped; the
        `saturated` output is 1 while any joint is clipped.
        """

        def _construct(self, plant, n_players, effort_limit=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.plant_double = plant
            self.n_players = int(n_players)
            self.effort_limit = None if effort_limit is None else np.array(effort_limit,
                                                                           dtype=float)
            if T == float:
                self.plant = plant
            else:
                self.plant = plant.ToScalarType[T]()
            self.plant_context = self.plant.CreateDefaultContext()
            self.forces = MultibodyForces_[T](self.plant)
            nq, nv = self.plant.num_positions(), self.plant.num_velocities()
            self.nv = nv
            self.state = self.DeclareVectorInputPort("state", nq + nv)
            self.vdot_desired = self.DeclareVectorInputPort("vdot_desired", nv)
            self.u = [self.DeclareVectorInputPort(f"u{i}", nv) for i in range(self.n_players)]
            self.tau = self.DeclareVectorOutputPort("tau", nv, self.CalcTau)
            self.saturated = self.DeclareVectorOutputPort("saturated", 1, self.CalcSaturated)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.plant_double, other.n_players, other.effort_limit,
                            converter=converter)

        def _computed_torque(self, context):
            ctx = self.plant_context
            self.plant.SetPositionsAndVelocities(ctx, self.state.Eval(context))
            vdot = self.vdot_desired.Eval(context)
            for port in self.u:
                vdot = vdot - port.Eval(context)
            self.plant.CalcForceElementsContribution(ctx, self.forces)
            return self.plant.CalcInverseDynamics(ctx, vdot, self.forces)

        def CalcTau(self, context, output):
            tau = self._computed_torque(context)
            if self.effort_limit is not None:
                lim = self.effort_limit
                tau = np.array([max(-lim[k], min(lim[k], tau[k])) for k in range(self.nv)])
            output.SetFromVector(tau)

        def CalcSaturated(self, context, output):
            # tau is clipped exactly at the limits, so saturated <=> |tau_k| = limit_k.
            if self.effort_limit is None:
                output.SetFromVector([0.0])
                return
            tau = self.tau.Eval(context)
            at_limit = any(abs(tau[k]) >= self.effort_limit[k] for k in range(self.nv))
            output.SetFromVector([1.0 if at_limit else 0.0])

    return Impl


NashTorqueLaw = NashTorqueLaw_[None]
