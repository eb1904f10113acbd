"""The controller process's last stage before the robot: watchdog, guards, torque rate.

Every control period, from the controller's torque, the measured state and its stamp:
  - a guard trips when a measured position comes within `margin` of a joint limit, a
    speed exceeds its limit, or the state is not finite: hold for the rest of the run
    (mode GUARD, a safety stop);
  - the watchdog: a state older than `state_timeout` (its stamp against the wall clock):
    hold the last fresh position (mode STALE) until a fresh state comes;
  - else send the torque (mode TORQUE), its change limited to `torque_rate` N m/s and
    clipped at the effort limits.
A hold is a POSITION_MODE command (the robot's own position hold). The command is an
lcmt_iiwa_command (diagrams.hardware.messages gives the mapping to Baxter's), and, when
`suppress` is on, an lcmt_header to suppress the robot's gravity compensation.
"""

from __future__ import annotations

import time

import drake
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from baxter_nash.systems.torque_interface import fill_position_command, fill_torque_command

TORQUE, STALE, GUARD = 0.0, 1.0, 2.0
MODE_NAMES = {TORQUE: "torque", STALE: "holding (stale joint state)",
              GUARD: "holding (guard tripped)"}
JOINT_LIMIT, SPEED, NOT_FINITE = 1.0, 2.0, 3.0
TRIP_NAMES = {JOINT_LIMIT: "joint limit", SPEED: "speed limit", NOT_FINITE: "state not finite"}
# the state [mode, trip time, trip reason, tripped joint]
_MODE, _TRIP_T, _TRIP_WHY, _TRIP_JOINT = range(4)


class CommandGuard(LeafSystem):
    """Inputs `torque` (n), `state` ([q; v] measured), `time_measured` (its stamp, s);
    outputs `command` (lcmt_iiwa_command), `suppress` (lcmt_header), `mode`,
    `message_age` (s) and `torque_sent` (n; the hold position's torque is not known here:
    NaN). A state's age is the wall clock (time.time()) now less its stamp."""

    def __init__(self, period, lower, upper, speed_limit, effort_limit, margin, state_timeout,
                 torque_rate):
        LeafSystem.__init__(self)
        self.n = n = len(effort_limit)
        self.period = float(period)
        self.low = np.asarray(lower, dtype=float) + margin
        self.high = np.asarray(upper, dtype=float) - margin
        self.speed = np.asarray(speed_limit, dtype=float)
        self.effort = np.asarray(effort_limit, dtype=float)
        self.state_timeout, self.step = float(state_timeout), float(torque_rate) * self.period
        self.torque = self.DeclareVectorInputPort("torque", n)
        self.state = self.DeclareVectorInputPort("state", 2 * n)
        self.time_measured = self.DeclareVectorInputPort("time_measured", 1)
        self._status = self.DeclareDiscreteState(BasicVector([TORQUE, -1.0, 0.0, -1.0]))
        self._sent = self.DeclareDiscreteState(n)           # the last torque sent
        self._hold = self.DeclareDiscreteState(n)           # the last fresh position
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self.Update)
        self._decision = self.DeclareVectorOutputPort("decision", 4 + n, self.CalcDecision)
        self.DeclareAbstractOutputPort("command", lambda: AbstractValue.Make(
            drake.lcmt_iiwa_command()), self.CalcCommand)
        self.DeclareAbstractOutputPort("suppress", lambda: AbstractValue.Make(
            drake.lcmt_header()), self.CalcSuppress)
        self.DeclareVectorOutputPort("mode", 1, self.CalcMode)
        self.DeclareVectorOutputPort("message_age", 1, self.CalcAge)
        self.DeclareVectorOutputPort("torque_sent", n, self.CalcTorqueSent)

    def set_hold(self, context, q):
        """The position to hold before a fresh state (the first one received)."""
        context.SetDiscreteState(self._hold, np.asarray(q, dtype=float))

    def _now(self, context):
        return time.time()

    def _age(self, context):
        return self._now(context) - self.time_measured.Eval(context)[0]

    def _trip(self, x):
        """(reason, joint) of a guard the measured state x trips, or (0, -1)."""
        q, v = x[:self.n], x[self.n:]
        if not np.all(np.isfinite(x)):
            return NOT_FINITE, int(np.argmax(~np.isfinite(x)) % self.n)
        out = (q < self.low) | (q > self.high)
        if out.any():
            return JOINT_LIMIT, int(np.argmax(out))
        fast = np.abs(v) > self.speed
        if fast.any():
            return SPEED, int(np.argmax(fast))
        return 0.0, -1

    def CalcDecision(self, context, output):
        """[mode, trip reason, tripped joint, the state's age, torque (NaN: a hold)]."""
        age = self._age(context)
        mode, trip, tau = self._decide_now(context, age)
        why, joint = trip if trip is not None else (0.0, -1.0)
        output.SetFromVector(np.concatenate([[mode, why, joint, age],
                                             np.full(self.n, np.nan) if tau is None else tau]))

    def _decide(self, context):
        """(mode, trip (reason, joint) or None, torque or None), cached (output
        `decision`)."""
        d = self._decision.Eval(context)
        return d[0], ((d[1], d[2]) if d[0] == GUARD else None), (
            d[4:] if d[0] == TORQUE else None)

    def _decide_now(self, context, age):
        """(mode, trip (reason, joint), torque or None) for a state `age` s old."""
        status = context.get_discrete_state(self._status).get_value()
        if status[_MODE] == GUARD:
            return GUARD, (status[_TRIP_WHY], status[_TRIP_JOINT]), None
        why, joint = self._trip(self.state.Eval(context))
        if why:
            return GUARD, (why, joint), None
        if age > self.state_timeout:
            return STALE, None, None
        last = context.get_discrete_state(self._sent).get_value()
        tau = np.clip(self.torque.Eval(context), last - self.step, last + self.step)
        return TORQUE, None, np.clip(tau, -self.effort, self.effort)

    def CalcCommand(self, context, output):
        tau = self._decide(context)[2]
        utime = round(self._now(context) * 1e6)
        if tau is not None:
            fill_torque_command(output.get_mutable_value(), utime, tau)
        else:
            fill_position_command(output.get_mutable_value(), utime,
                                  context.get_discrete_state(self._hold).get_value())

    def CalcSuppress(self, context, output):
        msg = output.get_mutable_value()
        msg.utime = int(round(self._now(context) * 1e6))
        msg.seq = int(round(context.get_time() / self.period)) % 2**31

    def CalcMode(self, context, output):
        output.SetAtIndex(0, self._decide(context)[0])

    def CalcAge(self, context, output):
        output.SetAtIndex(0, self._decision.Eval(context)[3])

    def CalcTorqueSent(self, context, output):
        output.SetFromVector(self._decision.Eval(context)[4:])

    def Update(self, context, discrete_state):
        mode, trip, tau = self._decide(context)
        status = context.get_discrete_state(self._status).get_value().copy()
        if mode == GUARD and status[_MODE] != GUARD:
            status[_TRIP_T], (status[_TRIP_WHY], status[_TRIP_JOINT]) = context.get_time(), trip
        status[_MODE] = mode
        discrete_state.get_mutable_vector(self._status).SetFromVector(status)
        if tau is not None:
            discrete_state.get_mutable_vector(self._sent).SetFromVector(tau)
            discrete_state.get_mutable_vector(self._hold).SetFromVector(
                self.state.Eval(context)[:self.n])

    def trip(self, context):
        """(time, reason name, joint index) of the guard that tripped, or None."""
        s = context.get_discrete_state(self._status).get_value()
        if s[_MODE] != GUARD:
            return None
        return float(s[_TRIP_T]), TRIP_NAMES[s[_TRIP_WHY]], int(s[_TRIP_JOINT])
