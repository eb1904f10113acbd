"""The robot interface's configuration: how `baxter-nash robot` and `baxter-nash drive`
talk over LCM, Baxter's torque-mode rules the robot applies, the controller process's
safety guards, and the faults a test injects (the scenario's `robot_interface:` section).

Baxter's rules (../shared/reference/baxter_hardware.md, SDK wiki "Arm Control Modes"
and "Zero-G Mode"): the robot adds its own gravity compensation to every torque command
unless a suppress message arrives faster than 5 Hz (`suppress_timeout_s` 0.2 s between
them at most); 0.2 s without a command (`command_timeout_s`) and it falls back to
position mode, holding where it is. The stiffness of that hold is not published:
`hold_bandwidth_hz` sets it (an assumption), kp = M_kk w^2 and kd = 2 M_kk w on each
joint's own inertia at the held posture, w = 2 pi hold_bandwidth_hz.
"""

from dataclasses import dataclass, field

from baxter_nash.diagrams.config.validators import check_range, fail

DRAKE_DEFAULT_URL = "udpm://239.241.129.92:20185?ttl=0"   # ttl=0: never leaves the host


@dataclass
class Channels:
    """LCM channel names (Baxter's ROS topics they stand for, see docs/ros_bridge.md)."""

    state: str = "BAXTER_LEFT_JOINT_STATE"            # /robot/joint_states (left arm)
    command: str = "BAXTER_LEFT_JOINT_COMMAND"        # /robot/limb/left/joint_command
    suppress_gravity: str = "BAXTER_LEFT_SUPPRESS_GRAVITY"  # .../suppress_gravity_compensation


@dataclass
class StateFaults:
    """Faults the robot injects into its joint-state stream (tests and benchmarks): each
    message is lost with probability drop_fraction (seeded from the scenario), and none
    is sent from pause_at_s for pause_for_s (robot time). A lost message is not sent; the
    controller keeps its last one, which ages."""

    drop_fraction: float = 0.0
    pause_at_s: float = 0.0
    pause_for_s: float = 0.0

    @property
    def any(self):
        return bool(self.drop_fraction or self.pause_for_s)


@dataclass
class RobotInterface:
    """The two processes' LCM link, Baxter's torque-mode rules and the drive's guards.

    lcm_url: the LCM bus (`--lcm-url`); memq:// for one process.
    command_timeout_s: the robot holds its position this long after the last command.
    suppress_timeout_s: the robot's gravity compensation is off while the last suppress
      message is younger than this (Baxter: faster than 5 Hz); suppress_rate_hz: how often
      the drive sends one when the scenario's hardware.gravity_compensation is
      "suppressed".
    hold_bandwidth_hz: the robot's position hold (an assumption, see the module).
    state_timeout_s: the drive's watchdog: a joint state older than this and it sends the
      hold command (position mode at the last fresh position) until a fresh one comes.
    joint_limit_margin_rad, speed_limit_scale: the drive's guards: a measured position
      within this margin of a joint limit, or a speed above this many times its limit,
      and it holds for the rest of the run (a safety stop).
    torque_rate_limit_nm_s: the drive's commanded torque changes at most this fast.
    wait_for_robot_s: how long the drive waits for the first joint state.
    """

    lcm_url: str = DRAKE_DEFAULT_URL
    channels: Channels = field(default_factory=Channels)
    command_timeout_s: float = 0.2
    suppress_timeout_s: float = 0.2
    suppress_rate_hz: float = 10.0
    hold_bandwidth_hz: float = 2.0
    state_timeout_s: float = 0.02
    joint_limit_margin_rad: float = 0.01
    speed_limit_scale: float = 1.0
    torque_rate_limit_nm_s: float = 20000.0
    wait_for_robot_s: float = 10.0
    state_faults: StateFaults = field(default_factory=StateFaults)

    def validate(self, prefix, control_period):
        p = prefix
        if not self.lcm_url or "://" not in self.lcm_url:
            fail(f"{p}.lcm_url", self.lcm_url, f"give an LCM URL such as {DRAKE_DEFAULT_URL} "
                                               "or memq://")
        for name in ("state", "command", "suppress_gravity"):
            if not getattr(self.channels, name):
                fail(f"{p}.channels.{name}", getattr(self.channels, name), "give a channel name")
        check_range(f"{p}.command_timeout_s", self.command_timeout_s, 1e-3, 10.0)
        check_range(f"{p}.suppress_timeout_s", self.suppress_timeout_s, 1e-3, 10.0)
        check_range(f"{p}.suppress_rate_hz", self.suppress_rate_hz, 0.1, 1000.0)
        if 1.0 / self.suppress_rate_hz >= self.suppress_timeout_s:
            fail(f"{p}.suppress_rate_hz", self.suppress_rate_hz,
                 f"send suppress messages faster than 1/{p}.suppress_timeout_s "
                 f"({1.0 / self.suppress_timeout_s:g} Hz), or the robot compensates anyway")
        check_range(f"{p}.hold_bandwidth_hz", self.hold_bandwidth_hz, 0.01, 50.0)
        check_range(f"{p}.state_timeout_s", self.state_timeout_s, 1e-4, 10.0)
        if control_period and self.state_timeout_s < control_period:
            fail(f"{p}.state_timeout_s", self.state_timeout_s,
                 f"it must be at least one control period ({control_period:g} s)")
        check_range(f"{p}.joint_limit_margin_rad", self.joint_limit_margin_rad, 0.0, 0.5)
        check_range(f"{p}.speed_limit_scale", self.speed_limit_scale, 0.1, 10.0)
        check_range(f"{p}.torque_rate_limit_nm_s", self.torque_rate_limit_nm_s, 1.0, 1e7)
        check_range(f"{p}.wait_for_robot_s", self.wait_for_robot_s, 0.0, 3600.0)
        f = self.state_faults
        check_range(f"{p}.state_faults.drop_fraction", f.drop_fraction, 0.0, 0.9)
        check_range(f"{p}.state_faults.pause_at_s", f.pause_at_s, 0.0, 3600.0)
        check_range(f"{p}.state_faults.pause_for_s", f.pause_for_s, 0.0, 3600.0)
        return self
