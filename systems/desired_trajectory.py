"""The desired trajectory source of Assumption 1: [q_des; v_des; vdot_des](t) from Drake.

A `SmoothJointTrajectory` evaluated as a Drake PiecewisePolynomial by Drake's own
TrajectorySource, so that the source costs no Python per evaluation; its one output is
the stack [q_des; v_des; vdot_des] (3n), which the closed loop splits by a Demultiplexer.
"""

from __future__ import annotations

from pydrake.systems.primitives import TrajectorySource

from baxter_nash.systems.joint_trajectory import SmoothJointTrajectory


class DesiredTrajectory(TrajectorySource):
    """Output `desired` = [q_des; v_des; vdot_des](t + lead), held at rest beyond the ends.

    lead > 0 evaluates the trajectory ahead of time (latency compensation).
    """

    def __init__(self, trajectory: SmoothJointTrajectory, lead=0.0):
        TrajectorySource.__init__(self, trajectory.to_piecewise_polynomial(lead), 0, True)
        self.trajectory = trajectory
        self.lead = float(lead)
        self.n = trajectory.n
        self.desired = self.get_output_port()
