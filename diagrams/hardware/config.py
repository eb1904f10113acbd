"""The hardware slot's configuration: what stands between the controller and the arm.

Each effect is a field, every one off by default: `Hardware()` is the ideal arm, which
builds nothing (the controller's torque reaches the arm unchanged and the controller reads
the true state). Any effect on, `add_to` adds the twin (hardware.twin.Twin, one Drake
Diagram). Baxter's own gravity compensation is one of the effects (`gravity_compensation:
robot`, which the real robot applies whenever it is enabled; computed from the true arm
it adds nothing but moves g out of the controller's law). The figures of
scenarios/baxter_twin.yaml, with their sources and assumptions, are in the README.

Timing: a controller sampled at `control_rate_hz` sees the latest published sensor
sample; where a sensor sample and a control tick fall at the same instant, the tick
uses the previous sample (Drake updates every discrete state of an instant from the
values before it), which is the sensor read of one period. Its command reaches the
joints `command_latency_s` after the tick (`latency_samples` gives the loop's total).
"""

from dataclasses import dataclass, field

from baxter_nash.diagrams.config.validators import (check_bool, check_choice, check_range,
                                                    check_whole_periods, fail)
from baxter_nash.diagrams.hardware.twin import HardwarePorts, add_twin

GRAVITY_COMPENSATION = ("robot", "suppressed")
GRAVITY_MODELS = ("calibrated", "nominal")
RATE_MAX_HZ = 1.0e5


@dataclass
class Hardware:
    """Baxter's torque interface, actuators and sensors between controller and arm.

    Torque interface:
      control_rate_hz: the controller runs sampled at this rate, its command held
        (ZeroOrderHold); 0: continuous-time controller. Rethink's torque example: 1000.
      command_latency_s: from a control tick to the torque at the joints
        (DiscreteTimeDelay), a whole number of control periods.
      gravity_compensation: "robot" (the real Baxter's default: the robot adds g(q) to
        every command, so controllers leave g out of their law) or "suppressed" (nothing
        added: the controller's law includes g; the ideal arm's).
      gravity_model: the robot's own model for it, "calibrated" (the true arm; the
        robot is calibrated on itself) or "nominal" (the URDF's figures).
      gravity_model_error: relative error of that model's g (its masses times 1 + this).
      saturation: clip the torque at the effort limits (N m; Drake's Saturation).
    Actuators:
      torque_bandwidth_hz: the series-elastic actuators' torque tracking as a
        first-order lag of this bandwidth; 0: ideal.
      coulomb_friction_nm, viscous_friction_nms: per-joint friction unknown to the
        controller (empty: none); friction_scale: a factor on both (a campaign varies
        the friction level with it); friction_smoothing_rad_s: the Coulomb term's
        tanh smoothing speed.
      backlash_rad: per-joint dead band (total play) between link and sensor.
    Sensing (need sensor_rate_hz > 0):
      sensor_rate_hz: joint states published at this rate (SDK: 100 by default, up
        to 800 reliably, 1000 on the motor loop); 0: the controller reads the state.
      sensor_latency_s: delay after the read, a whole number of sensor periods.
      encoder_ticks: ticks per revolution of the joint encoders (RotaryEncoders);
        0: not quantised.
      position_noise_rad: standard deviation of Gaussian noise on each position
        (RandomSource, seeded from the scenario's seed).
      velocity_filter_hz: the velocity estimate is the backward difference of the
        sampled positions (DiscreteDerivative), low-pass filtered at this cut-off;
        0: unfiltered.
    """

    control_rate_hz: float = 0.0
    command_latency_s: float = 0.0
    gravity_compensation: str = "suppressed"
    gravity_model: str = "calibrated"
    gravity_model_error: float = 0.0
    saturation: bool = False
    torque_bandwidth_hz: float = 0.0
    coulomb_friction_nm: list[float] = field(default_factory=list)
    viscous_friction_nms: list[float] = field(default_factory=list)
    friction_scale: float = 1.0
    friction_smoothing_rad_s: float = 0.01
    backlash_rad: list[float] = field(default_factory=list)
    sensor_rate_hz: float = 0.0
    sensor_latency_s: float = 0.0
    encoder_ticks: int = 0
    position_noise_rad: float = 0.0
    velocity_filter_hz: float = 0.0

    def validate(self, prefix, n_joints):
        p = prefix
        check_range(f"{p}.control_rate_hz", self.control_rate_hz, 0.0, RATE_MAX_HZ)
        check_range(f"{p}.command_latency_s", self.command_latency_s, 0.0, 1.0)
        if self.command_latency_s and not self.control_rate_hz:
            fail(f"{p}.command_latency_s", self.command_latency_s,
                  f"a latency needs a sampled controller; set {p}.control_rate_hz")
        if self.control_rate_hz:
            check_whole_periods(f"{p}.command_latency_s", self.command_latency_s, self.control_period,
                      f"{p}.control_rate_hz")
        check_choice(f"{p}.gravity_compensation", self.gravity_compensation,
                     GRAVITY_COMPENSATION)
        check_choice(f"{p}.gravity_model", self.gravity_model, GRAVITY_MODELS)
        check_range(f"{p}.gravity_model_error", self.gravity_model_error, -0.5, 0.5)
        check_bool(f"{p}.saturation", self.saturation)
        check_range(f"{p}.torque_bandwidth_hz", self.torque_bandwidth_hz, 0.0, RATE_MAX_HZ)
        for name in ("coulomb_friction_nm", "viscous_friction_nms", "backlash_rad"):
            self._per_joint(f"{p}.{name}", getattr(self, name), n_joints)
        check_range(f"{p}.friction_scale", self.friction_scale, 0.0, 100.0)
        check_range(f"{p}.friction_smoothing_rad_s", self.friction_smoothing_rad_s, 1e-6, 10.0)
        self._validate_sensing(p)
        return self

    def _per_joint(self, name, values, n):
        if not values:
            return
        if len(values) != n:
            fail(name, values, f"give {n} per-joint values, or [] for none")
        for k, v in enumerate(values):
            check_range(f"{name}[{k}]", v, 0.0, 1e3)

    def _validate_sensing(self, p):
        check_range(f"{p}.sensor_rate_hz", self.sensor_rate_hz, 0.0, RATE_MAX_HZ)
        check_range(f"{p}.sensor_latency_s", self.sensor_latency_s, 0.0, 1.0)
        check_range(f"{p}.encoder_ticks", self.encoder_ticks, 0, 2**31 - 1, integer=True)
        check_range(f"{p}.position_noise_rad", self.position_noise_rad, 0.0, 1.0)
        check_range(f"{p}.velocity_filter_hz", self.velocity_filter_hz, 0.0, RATE_MAX_HZ)
        needs = [name for name, on in (("sensor_latency_s", self.sensor_latency_s),
                                       ("encoder_ticks", self.encoder_ticks),
                                       ("position_noise_rad", self.position_noise_rad),
                                       ("velocity_filter_hz", self.velocity_filter_hz),
                                       ("backlash_rad", any(self.backlash_rad))) if on]
        if needs and not self.sensor_rate_hz:
            fail(f"{p}.{needs[0]}", getattr(self, needs[0]),
                  f"sensing effects need sampled sensors; set {p}.sensor_rate_hz")
        if self.sensor_rate_hz:
            check_whole_periods(f"{p}.sensor_latency_s", self.sensor_latency_s, self.sensor_period,
                      f"{p}.sensor_rate_hz")
            if self.velocity_filter_hz and self.velocity_filter_hz >= 0.5 * self.sensor_rate_hz:
                fail(f"{p}.velocity_filter_hz", self.velocity_filter_hz,
                      f"it must be below half the sensor rate ({0.5 * self.sensor_rate_hz:g} Hz)")

    @property
    def is_ideal(self):
        """Every effect off: the ideal arm (nothing is built)."""
        return not (self.control_rate_hz or self.gravity_by_robot or self.saturation
                    or self.torque_bandwidth_hz or any(self.coulomb) or any(self.viscous)
                    or self.sensing)

    @property
    def name(self):
        """What this hardware is, for summaries and figure titles."""
        return "the ideal arm" if self.is_ideal else "the twin"

    def add_to(self, builder, inputs):
        """The hardware between the controller's command and the arm: nothing on the ideal
        arm, else the Twin diagram wired to the world's plant (hardware.twin)."""
        if self.is_ideal:
            return HardwarePorts.ideal(inputs)
        return add_twin(builder, self, inputs)

    @property
    def coulomb(self):
        """The Coulomb levels as simulated: coulomb_friction_nm times friction_scale."""
        return [self.friction_scale * c for c in self.coulomb_friction_nm]

    @property
    def viscous(self):
        return [self.friction_scale * c for c in self.viscous_friction_nms]

    @property
    def gravity_by_robot(self):
        return self.gravity_compensation == "robot"

    @property
    def control_period(self):
        return 1.0 / self.control_rate_hz if self.control_rate_hz else 0.0

    @property
    def sensor_period(self):
        return 1.0 / self.sensor_rate_hz if self.sensor_rate_hz else 0.0

    @property
    def sensing(self):
        return self.sensor_rate_hz > 0

    def latency_samples(self):
        """(measurement age, command delay) in seconds, as the loop realises them: the
        measured state a control tick uses was sampled this long before the tick (one
        sensor period for the read, plus sensor_latency_s), and its command acts this
        long after it."""
        age = (self.sensor_period + self.sensor_latency_s) if self.sensing else 0.0
        return age, self.command_latency_s
