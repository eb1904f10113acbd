"""One Drake LeafSystem per idea of the paper; float and AutoDiffXd (for Linearize)."""

from .desired_trajectory import DesiredTrajectory, DesiredTrajectory_, SmoothJointTrajectory
from .game_cost import GameCost, GameCost_
from .nash_player import NashPlayer, NashPlayer_
from .torque_law import NashTorqueLaw, NashTorqueLaw_
from .tracking_error import TrackingError, TrackingError_

__all__ = ["DesiredTrajectory", "DesiredTrajectory_", "SmoothJointTrajectory", "GameCost",
           "GameCost_", "NashPlayer", "NashPlayer_", "NashTorqueLaw", "NashTorqueLaw_",
           "TrackingError", "TrackingError_"]
