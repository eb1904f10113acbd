"""Drake systems for the paper's ideas and for what Drake lacks (float and AutoDiffXd)."""

from baxter_nash.systems.backlash import Backlash
from baxter_nash.systems.command_guard import CommandGuard
from baxter_nash.systems.gate import Gate
from baxter_nash.systems.joint_state_publisher import JointStatePublisher
from baxter_nash.systems.lcm_inbox import LcmInbox
from baxter_nash.systems.torque_interface import TorqueInterface
from baxter_nash.systems.wall_clock import WallClock
from baxter_nash.systems.contact_monitor import ContactMonitor
from baxter_nash.systems.desired_trajectory import DesiredTrajectory
from baxter_nash.systems.error_integrator import ErrorIntegrator, ErrorIntegrator_
from baxter_nash.systems.joint_friction import JointFriction, JointFriction_
from baxter_nash.systems.known_payload import KnownPayload
from baxter_nash.systems.joint_trajectory import SmoothJointTrajectory
from baxter_nash.systems.state_predictor import StatePredictor
from baxter_nash.systems.nash_player import NashPlayer, ScheduledNashPlayer, ScheduledNashPlayer_
from baxter_nash.systems.torque_law import AccelerationCommand
from baxter_nash.systems.tracking_error import TrackingError, tracking_error_matrix

__all__ = ["CommandGuard", "Gate", "JointStatePublisher", "LcmInbox", "TorqueInterface", "WallClock", "ContactMonitor", "KnownPayload", "ErrorIntegrator", "ErrorIntegrator_", "StatePredictor", "Backlash", "JointFriction", "JointFriction_", "DesiredTrajectory", "SmoothJointTrajectory", "NashPlayer", "ScheduledNashPlayer",
           "ScheduledNashPlayer_", "AccelerationCommand", "TrackingError",
           "tracking_error_matrix"]
