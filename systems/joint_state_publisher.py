"""The robot's joint-state stream: an lcmt_iiwa_status published every period, stamped
with the wall-clock time of its sample, and the faults a test injects (lost messages,
a pause). Drake's LcmPublisherSystem publishes every period without fail; this one may
not, which is what it is for.

The stamp is input `time_measured` (s since the epoch), as Drake's IiwaStatusSender
takes it: the robot feeds both the same WallClock, the instant the state was read.
"""

from __future__ import annotations

import drake
import numpy as np
from pydrake.systems.framework import LeafSystem


class JointStatePublisher(LeafSystem):
    """Inputs `measured_state` ([q; v]), `torque_commanded`, `torque_measured`,
    `gravity`, `position_commanded` (n each) and `time_measured` (1: the stamp, s);
    publishes on `channel` every `period` unless the tick is lost (`lost`: a boolean per
    tick, or None)."""

    def __init__(self, lcm, channel, n, period, lost=None):
        LeafSystem.__init__(self)
        self.lcm, self.channel, self.n, self.period = lcm, channel, n, float(period)
        self.lost = np.zeros(0, dtype=bool) if lost is None else np.asarray(lost, dtype=bool)
        self.measured_state = self.DeclareVectorInputPort("measured_state", 2 * n)
        self.torque_commanded = self.DeclareVectorInputPort("torque_commanded", n)
        self.torque_measured = self.DeclareVectorInputPort("torque_measured", n)
        self.gravity = self.DeclareVectorInputPort("gravity", n)
        self.position_commanded = self.DeclareVectorInputPort("position_commanded", n)
        self.time_measured = self.DeclareVectorInputPort("time_measured", 1)
        self.DeclarePeriodicPublishEvent(self.period, 0.0, self.Publish)

    def Publish(self, context):
        t = context.get_time()
        k = int(round(t / self.period))
        if k < self.lost.size and self.lost[k]:
            return
        x = self.measured_state.Eval(context)
        msg = drake.lcmt_iiwa_status()
        msg.utime = int(round(self.time_measured.Eval(context)[0] * 1e6))
        msg.num_joints = self.n
        msg.joint_position_measured = list(x[:self.n])
        msg.joint_velocity_estimated = list(x[self.n:])
        msg.joint_position_commanded = list(self.position_commanded.Eval(context))
        msg.joint_position_ipo = list(x[:self.n])
        msg.joint_torque_measured = list(self.torque_measured.Eval(context))
        msg.joint_torque_commanded = list(self.torque_commanded.Eval(context))
        msg.joint_torque_external = list(self.gravity.Eval(context))
        self.lcm.Publish(channel=self.channel, buffer=msg.encode())
