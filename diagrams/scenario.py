"""The scenario: one dataclass of the slots and Drake's own configs, loaded from YAML with
Drake's yaml_load_typed, with text overrides applied over the file (as Drake's
hardware_sim does).

    arm:               !Baxter {} | !Description {robot: panda} | !Urdf {...}  (the arm slot)
    controller:        !Nash | !InverseDynamicsPD | ...   (the controller slot)
    world:             !Welded {} | !Contact {grasp: ...}  (the world slot)
    hardware:          between controller and plant (every effect off: the ideal arm)
    plant:             how the simulated arm departs from the manufacturer's model
    controller_model:  the controller's own model of the arm
    simulator_config:  Drake's SimulatorConfig (integrator, accuracy, max step)
    plant_config:      Drake's MultibodyPlantConfig (time_step 0: continuous plant)
    robot_interface:   the LCM link of `baxter-nash robot` and `drive` (run ignores it)
"""

import dataclasses
from dataclasses import dataclass, field

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from baxter_nash.diagrams.arm import ARMS, Arm, ArmDeviation, Baxter
from baxter_nash.diagrams.config.validators import check_integer, check_number
from baxter_nash.diagrams.config.yaml_schema import (ConfigError, dump_typed, load_data,
                                                    load_typed, read_text)
from baxter_nash.diagrams.controllers import CONTROLLERS, Controller, Nash
from baxter_nash.diagrams.hardware import Hardware
from baxter_nash.diagrams.hardware.interface import RobotInterface
from baxter_nash.diagrams.world import WORLDS, Welded, World, default_plant_config


def _default_simulator():
    return SimulatorConfig(integration_scheme="runge_kutta5", max_step_size=0.05,
                           accuracy=1e-10, use_error_control=True)


def as_welded(scenario):
    """The scenario's linearisable counterpart: its world's welded counterpart, on a
    continuous plant and on the ideal arm's hardware (see each world's
    `welded_counterpart`)."""
    return scenario.world.welded_counterpart(scenario)


SEED_MAX = 2**64 - 1          # Drake's RandomGenerator takes 64-bit seeds


@dataclass
class Scenario:
    """The pick-and-place run. See README and scenarios/example.yaml for every field."""

    arm: Arm = field(default_factory=Baxter)
    controller: Controller = field(default_factory=Nash)
    world: World = field(default_factory=Welded)
    hardware: Hardware = field(default_factory=Hardware)
    plant: ArmDeviation = field(default_factory=ArmDeviation)              # the simulated arm
    controller_model: ArmDeviation = field(default_factory=ArmDeviation)   # the controller's model
    seed: int = 0                    # seeds q(0) = q_des(0) + initial_error * U(0,1)^n
    initial_error: float = 0.05      # rad
    duration: float = 24.0           # simulated time, s
    trajectory_duration: float = 20.0  # the desired motion, s (then it holds)
    log_period: float = 0.01         # s between logged samples
    simulator_config: SimulatorConfig = field(default_factory=_default_simulator)
    plant_config: MultibodyPlantConfig = field(default_factory=default_plant_config)
    robot_interface: RobotInterface = field(default_factory=RobotInterface)

    @property
    def arm_description(self):
        """The arm slot's models.ArmDescription (in a world with a gripper, or with the
        gripper carried as one body, the arm that carries it)."""
        carries = (getattr(self.world, "needs_gripper", False) or self.plant.with_gripper
                   or self.controller_model.with_gripper)
        return self.arm.describe(gripper=carries)

    @property
    def n_joints(self):
        """The arm's number of joints, from its description."""
        return self.arm_description.n_joints

    def validate(self):
        """Raise ConfigError naming the first bad field; returns self."""
        if not isinstance(self.arm, ARMS):
            raise ConfigError(f"arm: {self.arm!r} is not an arm; choose "
                              + ", ".join(f"!{a.__name__}" for a in ARMS))
        self.arm.validate("arm")
        if not isinstance(self.controller, CONTROLLERS) and not hasattr(self.controller,
                                                                         "add_to"):
            raise ConfigError(f"controller: {self.controller!r} is not a controller; choose "
                              + ", ".join(f"!{c.__name__}" for c in CONTROLLERS))
        self.controller.validate("controller", self.n_joints)
        if hasattr(self.controller, "validate_arm"):
            self.controller.validate_arm("controller", self.arm_description)
        self.hardware.validate("hardware", self.n_joints)
        self._validate_rates()
        if not isinstance(self.world, WORLDS) and not hasattr(self.world, "add_to"):
            raise ConfigError(f"world: {self.world!r} is not a world; choose "
                              + ", ".join(f"!{w.__name__}" for w in WORLDS))
        self.world.validate(self)
        self.plant.validate("plant")
        self.controller_model.validate("controller_model")
        check_integer("seed", self.seed, 0, SEED_MAX)
        check_number("initial_error", self.initial_error, 0.0, 0.5, low_open=False)
        check_number("duration", self.duration, 0.0, 3600.0)
        check_number("trajectory_duration", self.trajectory_duration, 0.0, 3600.0)
        check_number("log_period", self.log_period, 0.0, self.duration / 2)
        self._validate_simulator()
        self._validate_plant_config()
        self.robot_interface.validate("robot_interface", self.hardware.control_period)
        return self

    def _validate_simulator(self):
        s = self.simulator_config
        schemes = GetIntegrationSchemes()
        if s.integration_scheme not in schemes:
            raise ConfigError(f"simulator_config.integration_scheme: {s.integration_scheme!r} "
                              f"is invalid; choose one of {', '.join(schemes)}")
        check_number("simulator_config.max_step_size", s.max_step_size, 0.0, 1.0)
        if s.use_error_control:
            check_number("simulator_config.accuracy", s.accuracy, 1e-14, 0.1)
        if s.start_time != 0.0:
            raise ConfigError(f"simulator_config.start_time: {s.start_time!r} is invalid; a "
                              "scenario starts at t = 0 (its trajectory and initial error do)")
        check_number("simulator_config.target_realtime_rate", s.target_realtime_rate, 0.0,
                     low_open=False)

    def _validate_rates(self):
        h, step = self.hardware.control_period, self.plant_config.time_step
        if h and step and abs(h - step) > 1e-12:
            raise ConfigError(f"plant_config.time_step: {step!r} is invalid with "
                              f"hardware.control_rate_hz {self.hardware.control_rate_hz:g}; a "
                              f"discrete plant samples the command at its own step, so make it "
                              f"the control period ({h:g} s) or 0 (continuous)")

    def _validate_plant_config(self):
        c = self.plant_config
        check_number("plant_config.time_step", c.time_step, 0.0, 0.01, low_open=False)
        if c.time_step and c.use_sampled_output_ports:
            raise ConfigError("plant_config.use_sampled_output_ports: true is refused for a "
                              "discrete plant; write false: the hardware's latencies and "
                              "Drake's linearisation of the loop count every discrete state "
                              "updating from the values before its instant, which a sampled "
                              "plant breaks")

    @property
    def exact_model(self):
        return self.plant == self.controller_model

    def as_dict(self):
        """The scenario as plain data (what metrics.json records); a controller or world
        from outside the package is recorded by its tag and fields."""
        outside = _outside_slots(self)
        defaults = {"controller": Nash(), "world": Welded()}
        inside = dataclasses.replace(self, **{k: defaults[k] for k in outside})
        d = load_data(dump_typed(inside))
        for k, v in outside.items():
            d[k] = {"_tag": f"!{type(v).__name__}",
                    **(dataclasses.asdict(v) if dataclasses.is_dataclass(v) else {})}
        return d


def _outside_slots(scenario):
    """{slot: value} of the slots holding a choice that is not one of the package's."""
    return {name: getattr(scenario, name) for name, kinds in
            (("controller", CONTROLLERS), ("world", WORLDS))
            if type(getattr(scenario, name)) not in kinds}


def load_scenario(filename, overrides=(), base=None):
    """A validated Scenario from a YAML file (fields absent keep `base`'s values), with
    each override (YAML text, as `--set` gives it) applied over it in turn."""
    return load_scenario_text(read_text(filename), f"config {filename}", base, overrides)


def load_scenario_text(text, name="config", base=None, overrides=()):
    """A validated Scenario from YAML text and overrides; `name` says where it came from."""
    cfg = load_typed(Scenario, text, base or Scenario(), name)
    return apply_overrides(cfg, overrides)


def apply_overrides(scenario, overrides):
    """The scenario with each YAML override applied over it in turn
    (yaml_load_typed(data=override, defaults=scenario)), validated."""
    for override in overrides:
        scenario = load_typed(Scenario, override, scenario, f"--set {override!r}")
    return scenario.validate()


def dump_scenario(scenario):
    """The scenario as YAML (reload it with load_scenario)."""
    outside = _outside_slots(scenario)
    if not outside:
        return dump_typed(scenario)
    import yaml
    names = ", ".join(type(v).__name__ for v in outside.values())
    return (f"# {names} is not one of the package's choices; this file records the run but "
            "cannot be loaded as is\n" + yaml.safe_dump(scenario.as_dict(), sort_keys=False))


def schema_reference():
    """Every field of a scenario with its default, as YAML (what `baxter-nash schema`
    prints): the defaults, then each choice of the controller and world slots with its
    own fields (the arm slot's too). Each class's docstring (and the README) says what a
    field means."""
    lines = ["# Every field of a scenario, at its default (baxter-nash schema).",
             "# Load any subset: absent fields keep these values.", "",
             dump_scenario(Scenario()).rstrip(), ""]
    for slot, kinds in (("arm", ARMS), ("controller", CONTROLLERS), ("world", WORLDS)):
        lines.append(f"# The {slot} slot's choices, each at its defaults:")
        for kind in kinds:
            text = dump_typed(dataclasses.replace(Scenario(), **{slot: kind()}))
            lines += ["# " + ln for ln in _slot_lines(text, slot)]
            lines += ["# " + ln for ln in _unset_lines(kind(), "  ")]
        lines.append("")
    return "\n".join(lines) + "\n"


def section_yaml(scenario, slot):
    """One top-level section of the scenario's YAML (e.g. its `controller:`), alone: an
    override that changes nothing else."""
    return "\n".join(_slot_lines(dump_typed(scenario), slot)).rstrip() + "\n"


def _unset_lines(config, indent):
    """`name: null` for each optional field left unset (which a dump omits), nested
    configs' included, e.g. a Nash game's custom `weights`."""
    out = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if value is None:
            out.append(f"{indent}{f.name}: null   # optional, unset by default")
        elif dataclasses.is_dataclass(value):
            inner = _unset_lines(value, indent + "  ")
            out += [f"{indent}{f.name}:  # (its unset fields)"] + inner if inner else []
    return out


def _slot_lines(text, slot):
    """The lines of `slot:` and its indented block in a dumped scenario."""
    out, inside = [], False
    for line in text.splitlines():
        if line.startswith(f"{slot}:"):
            inside = True
        elif inside and line and not line.startswith(" "):
            break
        if inside:
            out.append(line)
    return out
