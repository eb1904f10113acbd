"""Drake systems for the paper's ideas and for what Drake lacks (float and AutoDiffXd)."""

from .desired_trajectory import DesiredTrajectory
from .joint_trajectory import SmoothJointTrajectory
from .nash_player import NashPlayer, ScheduledNashPlayer, ScheduledNashPlayer_
from .torque_law import AccelerationCommand
from .tracking_error import TrackingError, tracking_error_matrix

__all__ = ["DesiredTrajectory", "SmoothJointTrajectory", "NashPlayer", "ScheduledNashPlayer",
           "ScheduledNashPlayer_", "AccelerationCommand", "TrackingError",
           "tracking_error_matrix"]
