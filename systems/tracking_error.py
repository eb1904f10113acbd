"""Tracking errors e1 = q_des - q and e2 = e1' + alpha e1 (spec eqs. (2)-(3)).

Linear in [q_des; v_des; q; v], so the system is Drake's MatrixGain with the matrix
D = [[I, 0, -I, 0], [alpha, I, -alpha, -I]]: no Python runs per evaluation, and Drake
converts it to AutoDiffXd for Linearize.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.primitives import MatrixGain


def tracking_error_matrix(alpha):
    """D with e = D [q_des; v_des; q; v] (eqs. (2)-(3))."""
    a = np.atleast_2d(np.asarray(alpha, dtype=float))
    n = a.shape[0]
    I, Z = np.eye(n), np.zeros((n, n))
    return np.block([[I, Z, -I, Z], [a, I, -a, -I]])


class TrackingError(MatrixGain):
    """Input `reference_and_state` = [q_des; v_des; q; v] (4n); output `e` = [e1; e2] (2n)."""

    def __init__(self, alpha):
        self.alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
        self.D = tracking_error_matrix(self.alpha)
        MatrixGain.__init__(self, self.D)
        self.n = self.alpha.shape[0]
        self.reference_and_state = self.get_input_port()
        self.e = self.get_output_port()
