"""Drake systems for the paper's ideas and for what Drake lacks (float and AutoDiffXd)."""

from .backlash import Backlash
from .contact_monitor import ContactMonitor
from .desired_trajectory import DesiredTrajectory
from .error_integrator import ErrorIntegrator, ErrorIntegrator_
from .joint_friction import JointFriction, JointFriction_
from .known_payload import KnownPayload
from .joint_trajectory import SmoothJointTrajectory
from .state_predictor import StatePredictor
from .nash_player import NashPlayer, ScheduledNashPlayer, ScheduledNashPlayer_
from .torque_law import AccelerationCommand
from .tracking_error import TrackingError, tracking_error_matrix

__all__ = ["ContactMonitor", "KnownPayload", "ErrorIntegrator", "ErrorIntegrator_", "StatePredictor", "Backlash", "JointFriction", "JointFriction_", "DesiredTrajectory", "SmoothJointTrajectory", "NashPlayer", "ScheduledNashPlayer",
           "ScheduledNashPlayer_", "AccelerationCommand", "TrackingError",
           "tracking_error_matrix"]
