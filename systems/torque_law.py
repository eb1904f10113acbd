"""The Nash torque law tau = M (qdd_des - sum_i u_i) + C q' + g (spec eq. (8)).

The law is computed torque at the commanded acceleration vdot_cmd = vdot_des - sum_i u_i:
`AccelerationCommand` forms vdot_cmd (Drake's MatrixGain on [vdot_des; u_1; ...; u_N]),
and Drake's InverseDynamics on the controller's own plant turns it into torque,
including the plant's force elements (gravity and joint damping). A controller plant
with gravity switched off gives the law without g, for a robot that adds its own
gravity compensation.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.primitives import MatrixGain


class AccelerationCommand(MatrixGain):
    """Input `acceleration_and_players` = [vdot_des; u_1; ...; u_N]; output `vdot_command`."""

    def __init__(self, n, n_players):
        I = np.eye(n)
        MatrixGain.__init__(self, np.hstack([I] + [-I] * n_players))
        self.n, self.n_players = n, n_players
        self.acceleration_and_players = self.get_input_port()
        self.vdot_command = self.get_output_port()
