"""The hardware slot's configuration: what stands between the controller and the arm.

Absent (`hardware:` not in the scenario) the controller's torque reaches the ideal arm
unchanged. Present, each effect is a field, off by default except Baxter's own gravity
compensation, which the real robot applies whenever it is enabled (see README).
"""


from dataclasses import dataclass

from .yaml_schema import ConfigError

GRAVITY_COMPENSATION = ("robot", "suppressed")


@dataclass
class Hardware:
    """Baxter's torque interface between the controller and the arm.

    gravity_compensation: "robot" (Baxter's default: the robot adds g(q) of the true
      arm to every command, so controllers leave g out of their law) or "suppressed"
      (the controller's own g acts, as with /suppress_gravity_compensation).
    saturation: clip the torque reaching the arm at the effort limits (N m).
    """

    gravity_compensation: str = "robot"
    saturation: bool = False

    def validate(self, prefix="hardware"):
        if self.gravity_compensation not in GRAVITY_COMPENSATION:
            raise ConfigError(f"{prefix}.gravity_compensation: {self.gravity_compensation!r} "
                              f"is invalid; choose one of {', '.join(GRAVITY_COMPENSATION)}")
        return self

    @property
    def gravity_by_robot(self):
        return self.gravity_compensation == "robot"
