"""The robot interface's messages: Drake's own LCM types, field by field Baxter's.

Joint state (robot -> controller), `lcmt_iiwa_status` for `sensor_msgs/JointState`
on /robot/joint_states (the left arm's seven joints, S0 ... W2, in that order):

    lcmt_iiwa_status            Baxter
    utime                       header.stamp (us since the epoch, when measured)
    num_joints                  len(name), the arm's joints only
    joint_position_measured     position
    joint_velocity_estimated    velocity
    joint_torque_measured       effort (the springs' deflection torque)
    joint_torque_commanded      JointCommand.command as the robot applies it
    joint_torque_external       gravity_compensation_torques.gravity_model_effort
    joint_position_commanded    the held position in position mode, else position
    joint_position_ipo          (unused) position

Command (controller -> robot), `lcmt_iiwa_command` for `baxter_core_msgs/JointCommand`
on /robot/limb/left/joint_command:

    num_torques = n, joint_torque  ->  mode TORQUE_MODE (3), command = joint_torque
    num_torques = 0, joint_position ->  mode POSITION_MODE (1), command = joint_position
    utime                           ->  (no field; ROS stamps the arrival)
    joint names                     ->  names: S0 ... W2, fixed by the order

Gravity suppression, `lcmt_header` (utime, seq) for `std_msgs/Empty` on
/robot/limb/left/suppress_gravity_compensation.
"""

from __future__ import annotations

import drake

from baxter_nash.systems.torque_interface import (POSITION_MODE, TORQUE_MODE, command_mode,
                                                  fill_position_command, fill_torque_command)

__all__ = ["POSITION_MODE", "TORQUE_MODE", "command_mode", "torque_command",
           "position_command", "suppress_message"]


def torque_command(utime, torque):
    """A TORQUE_MODE command."""
    return fill_torque_command(drake.lcmt_iiwa_command(), utime, torque)


def position_command(utime, position):
    """A POSITION_MODE command: hold `position`."""
    return fill_position_command(drake.lcmt_iiwa_command(), utime, position)


def suppress_message(utime, seq):
    msg = drake.lcmt_header()
    msg.utime, msg.seq, msg.frame_name = int(utime), int(seq) % 2**31, ""
    return msg
