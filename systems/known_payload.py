"""The weight of a payload the controller knows it holds, as joint torques.

Between `start` and `end` (the plan's lift and release), tau = J_P(q)' m g z_hat, with
J_P the translational Jacobian of the grasp point P on the controller's model: the
torque that holds the payload's weight. Its inertia (under 5 % of its weight at the
task's accelerations) is left out.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

GRAVITY = 9.81


class KnownPayload(LeafSystem):
    """Input `state` [q; v] of the arm; output `generalized_force` (zero outside the window)."""

    def __init__(self, plant, frame_name, offset, mass, start, end):
        super().__init__()
        self.plant = plant
        self._context = plant.CreateDefaultContext()
        self.frame = plant.GetFrameByName(frame_name)
        self.offset = np.asarray(offset, dtype=float).reshape(3, 1)
        self.weight = np.array([0.0, 0.0, mass * GRAVITY])
        self.start, self.end = float(start), float(end)
        n = plant.num_velocities()
        self.state = self.DeclareVectorInputPort("state", 2 * n)
        self.generalized_force = self.DeclareVectorOutputPort(
            "generalized_force", n, self.CalcGeneralizedForce)

    def CalcGeneralizedForce(self, context, output):
        t = context.get_time()
        if not (self.start <= t < self.end):
            output.SetFromVector(np.zeros(output.size()))
            return
        n = self.plant.num_positions()
        self.plant.SetPositions(self._context, self.state.Eval(context)[:n])
        J = self.plant.CalcJacobianTranslationalVelocity(
            self._context, JacobianWrtVariable.kV, self.frame, self.offset,
            self.plant.world_frame(), self.plant.world_frame())
        output.SetFromVector(J.T @ self.weight)
