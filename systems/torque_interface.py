"""Baxter's torque-mode interface as the robot applies it (the robot process's side).

At every instant the robot acts on the newest command and suppress message (a message
is new when its utime changed; the state, updated every control period, remembers
the last ones):
  - a TORQUE_MODE command: apply its torque (mode TORQUE);
  - a POSITION_MODE command: hold its position (mode POSITION);
  - no new command for command_timeout_s while in torque mode: hold the position
    measured then (mode HOLDING), as Baxter falls back to position mode.
The robot starts HOLDING its initial position. It adds its own gravity compensation
(output `gravity_gate` 1) except in torque mode while the last suppress message is younger
than suppress_timeout_s. A hold is a joint PD, kp (q_hold - q) - kd v, on the measured
state.
"""

from __future__ import annotations

import drake
import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

TORQUE_MODE, POSITION_MODE = 3, 1          # baxter_core_msgs/JointCommand's modes
TORQUE, POSITION, HOLDING = 0.0, 1.0, 2.0  # what the robot is doing
MODE_NAMES = {TORQUE: "torque", POSITION: "position (commanded)",
              HOLDING: "holding (no command)"}
_NEVER = -1.0e30
# the timing state: [mode, last command time, its utime, last suppress time, its utime]
_MODE, _COMMAND_T, _COMMAND_U, _SUPPRESS_T, _SUPPRESS_U = range(5)


class TorqueInterface(LeafSystem):
    """Inputs `command` ([utime, mode, n values], decode_command), `suppress` ([utime] of
    the newest suppress message), `measured_state`
    ([q; v], 2n); outputs `torque` (n), `gravity_gate` (1: the robot adds g(q)) and `mode`
    (TORQUE, POSITION, HOLDING), `position_commanded` (the held position, or the measured one
    in torque mode). Discrete, every `period`."""

    def __init__(self, n, period, command_timeout, suppress_timeout, kp, kd, q0):
        LeafSystem.__init__(self)
        self.n, self.period = n, float(period)
        self.command_timeout, self.suppress_timeout = command_timeout, suppress_timeout
        self.kp, self.kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
        self.command = self.DeclareVectorInputPort("command", 2 + n)
        self.suppress = self.DeclareVectorInputPort("suppress", 1)
        self.measured_state = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._timing = self.DeclareDiscreteState(
            BasicVector([HOLDING, _NEVER, 0.0, _NEVER, 0.0]))
        self._torque = self.DeclareDiscreteState(n)
        self._hold = self.DeclareDiscreteState(BasicVector(np.asarray(q0, dtype=float)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self.Update)
        self._decision = self.DeclareVectorOutputPort("decision", 5 + 2 * n, self.CalcDecision)
        self.DeclareVectorOutputPort("torque", n, self.CalcTorque)
        self.DeclareVectorOutputPort("gravity_gate", 1, self.CalcGravityGate)
        self.DeclareVectorOutputPort("mode", 1, self.CalcMode)
        self.DeclareVectorOutputPort("position_commanded", n, self.CalcPositionCommanded)

    def set_hold(self, context, q):
        """Start holding q (the robot at rest there, before any command)."""
        context.SetDiscreteState(self._hold, np.asarray(q, dtype=float))

    def status(self, context):
        """(mode, the time the last command arrived or None)."""
        s = context.get_discrete_state(self._timing).get_value()
        return float(s[_MODE]), (float(s[_COMMAND_T]) if s[_COMMAND_T] > _NEVER else None)

    def CalcDecision(self, context, output):
        s, torque, hold = self._decide(context)
        output.SetFromVector(np.concatenate([s, torque, hold]))

    def _current(self, context):
        """(timing state, torque, held position) at this instant (cached: output
        `decision`)."""
        d = self._decision.Eval(context)
        return d[:5], d[5:5 + self.n], d[5 + self.n:]

    def _decide(self, context):
        """What the robot does at this instant, from its state and the newest messages:
        (timing state, torque, held position)."""
        t = context.get_time()
        s = context.get_discrete_state(self._timing).get_value().copy()
        torque = context.get_discrete_state(self._torque).get_value()
        hold = context.get_discrete_state(self._hold).get_value()
        utime, kind, values = _split(self.command.Eval(context))
        if utime and utime != s[_COMMAND_U]:
            s[_COMMAND_T], s[_COMMAND_U] = t, utime
            if kind == TORQUE_MODE:
                s[_MODE], torque = TORQUE, values
            elif kind == POSITION_MODE:
                s[_MODE], hold = POSITION, values
        elif s[_MODE] == TORQUE and t - s[_COMMAND_T] >= self.command_timeout - 1e-9:
            s[_MODE], hold = HOLDING, self.measured_state.Eval(context)[:self.n]
        suppress_utime = self.suppress.Eval(context)[0]
        if suppress_utime and suppress_utime != s[_SUPPRESS_U]:
            s[_SUPPRESS_T], s[_SUPPRESS_U] = t, suppress_utime
        return s, torque, hold

    def CalcTorque(self, context, output):
        s, torque, hold = self._current(context)
        if s[_MODE] == TORQUE:
            output.SetFromVector(torque)
            return
        x = self.measured_state.Eval(context)
        output.SetFromVector(self.kp * (hold - x[:self.n]) - self.kd * x[self.n:])

    def CalcGravityGate(self, context, output):
        s = self._current(context)[0]
        suppressed = context.get_time() - s[_SUPPRESS_T] < self.suppress_timeout
        output.SetAtIndex(0, 0.0 if (s[_MODE] == TORQUE and suppressed) else 1.0)

    def CalcPositionCommanded(self, context, output):
        """The held position in a hold, else the measured one."""
        s, _, hold = self._current(context)
        if s[_MODE] == TORQUE:
            output.SetFromVector(self.measured_state.Eval(context)[:self.n])
        else:
            output.SetFromVector(hold)

    def CalcMode(self, context, output):
        output.SetAtIndex(0, self._current(context)[0][_MODE])

    def Update(self, context, discrete_state):
        s, torque, hold = self._current(context)
        discrete_state.get_mutable_vector(self._timing).SetFromVector(s)
        discrete_state.get_mutable_vector(self._torque).SetFromVector(torque)
        discrete_state.get_mutable_vector(self._hold).SetFromVector(hold)


def _split(command):
    return command[0], command[1], command[2:]


def decode_command(data, n):
    """An lcmt_iiwa_command's bytes as the `command` input: [utime, mode (TORQUE_MODE,
    POSITION_MODE, or 0: neither), its n values]."""
    msg = drake.lcmt_iiwa_command.decode(data)
    kind, values = command_mode(msg, n)
    if kind is None:
        return np.concatenate([[msg.utime, 0.0], np.zeros(n)])
    return np.concatenate([[msg.utime, kind], values])


def decode_header(data):
    """An lcmt_header's bytes as the `suppress` input: [utime]."""
    return np.array([float(drake.lcmt_header.decode(data).utime)])


def fill_torque_command(msg, utime, torque):
    """Make the lcmt_iiwa_command `msg` a TORQUE_MODE command (in place)."""
    msg.utime = int(utime)
    msg.num_joints, msg.joint_position = 0, []
    msg.num_torques, msg.joint_torque = len(torque), [float(t) for t in torque]
    return msg


def fill_position_command(msg, utime, position):
    """Make `msg` a POSITION_MODE command: hold `position` (in place)."""
    msg.utime = int(utime)
    msg.num_joints, msg.joint_position = len(position), [float(q) for q in position]
    msg.num_torques, msg.joint_torque = 0, []
    return msg


def command_mode(msg, n):
    """(TORQUE_MODE, torque) or (POSITION_MODE, position) of an lcmt_iiwa_command for n
    joints (num_torques n: torque mode; num_torques 0 and num_joints n: position mode),
    or (None, None) for one that is neither (the robot ignores it)."""
    if msg.num_torques == n and msg.num_joints in (0, n):
        return TORQUE_MODE, np.asarray(msg.joint_torque, dtype=float)
    if msg.num_torques == 0 and msg.num_joints == n:
        return POSITION_MODE, np.asarray(msg.joint_position, dtype=float)
    return None, None
