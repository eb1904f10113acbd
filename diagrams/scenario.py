"""The scenario: one dataclass, loaded from YAML with Drake's yaml_load_typed.

    controller:        !Nash | !InverseDynamicsPD | ...   (the controller slot)
    hardware:          the twin between controller and plant (absent: the ideal arm)
    plant:             how the simulated arm departs from the manufacturer's model
    controller_model:  the controller's own model of the arm
    simulator_config:  Drake's SimulatorConfig (integrator, accuracy, max step)
    plant_config:      Drake's MultibodyPlantConfig (time_step 0: continuous plant)
"""


import dataclasses
import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from baxter_nash import models

from baxter_nash.diagrams.controllers import CONTROLLERS, Controller, Nash
from baxter_nash.diagrams.world.contact import Grasp
from baxter_nash.diagrams.controllers.nash import check_number
from baxter_nash.diagrams.hardware.config import Hardware
from baxter_nash.diagrams.config.yaml_schema import ConfigError, dump_typed, load_typed, read_text

WORLDS = ("welded", "contact")
MASS_SCALE_RANGE = (0.01, 100.0)
PAYLOAD_MAX_KG = 200.0


@dataclass
class ArmModel:
    """How a Baxter model departs from the manufacturer's figures.

    mass_scale: every link's mass and inertia times this. payload_kg: a solid sphere
    of this mass welded at the gripper point. link_perturbation: a relative level by
    which each link's mass, rotational inertia and centre of mass are perturbed at
    random (drawn from the scenario's seed; see `link_changes`). damping_scale: the
    joints' damping (the URDF's 0.7 N m s/rad) times this. with_gripper: the contact
    world's gripper carried as one rigid body (its articulated fingers only in the
    contact world itself); payload_offset_m: the payload's centre this far beyond the
    gripper frame along its z (the gripper's grasp point is models.GRIPPER.tcp_offset).
    """

    mass_scale: float = 1.0
    payload_kg: float = 0.0
    link_perturbation: float = 0.0
    damping_scale: float = 1.0
    with_gripper: bool = False
    payload_offset_m: float = 0.0

    def validate(self, prefix):
        check_number(f"{prefix}.mass_scale", self.mass_scale, *MASS_SCALE_RANGE)
        check_number(f"{prefix}.payload_kg", self.payload_kg, 0.0, PAYLOAD_MAX_KG,
                     low_open=False)
        check_number(f"{prefix}.link_perturbation", self.link_perturbation, 0.0, 0.5,
                     low_open=False)
        check_number(f"{prefix}.damping_scale", self.damping_scale, 0.0, 100.0, low_open=False)
        check_number(f"{prefix}.payload_offset_m", self.payload_offset_m, -1.0, 1.0,
                     low_open=False)
        if not isinstance(self.with_gripper, bool):
            raise ConfigError(f"{prefix}.with_gripper: {self.with_gripper!r} is invalid; write "
                              "true or false")

    def link_changes(self, seed, stream):
        """{link: models.LinkChange} drawn at this level from (seed, stream): mass and
        inertia factors 1 + level N(0, 1) (at least 0.5), and the centre of mass moved
        by level |com| N(0, I/3) in the link frame. Empty at level 0."""
        if not self.link_perturbation:
            return {}
        rng = np.random.default_rng([seed, stream])
        level = self.link_perturbation
        changes = {}
        for name, com in zip(models.ARM.link_names, models.ARM.link_coms):
            m, i = np.maximum(0.5, 1.0 + level * rng.standard_normal(2))
            offset = level * np.linalg.norm(com) * rng.standard_normal(3) / np.sqrt(3.0)
            changes[name] = models.LinkChange(float(m), float(i), tuple(offset.tolist()))
        return changes


def _default_simulator():
    return SimulatorConfig(integration_scheme="runge_kutta5", max_step_size=0.05,
                           accuracy=1e-10, use_error_control=True)


def default_plant_config():
    return MultibodyPlantConfig(time_step=0.0, discrete_contact_approximation="lagged",
                                use_sampled_output_ports=False)


def as_welded(scenario):
    """The scenario's linearisable counterpart, on a continuous plant and without the
    hardware slot: a contact world becomes the welded world whose arm carries the gripper
    as one rigid body (fingers on the block, as the controller's model has it)."""
    if scenario.world != "contact":
        return dataclasses.replace(scenario, hardware=None, plant_config=default_plant_config())
    return dataclasses.replace(
        scenario, world="welded", hardware=None, plant_config=default_plant_config(),
        plant=dataclasses.replace(scenario.plant, with_gripper=True),
        controller_model=dataclasses.replace(scenario.controller_model, with_gripper=True))


@dataclass
class Scenario:
    """The pick-and-place run. See README and scenarios/example.yaml for every field."""

    controller: Controller = field(default_factory=Nash)
    hardware: typing.Optional[Hardware] = None
    world: str = "welded"            # "welded": block welded (exact checks); "contact"
    grasp: Grasp = field(default_factory=Grasp)    # the contact world's grasp
    plant: ArmModel = field(default_factory=ArmModel)              # the simulated arm
    controller_model: ArmModel = field(default_factory=ArmModel)   # the controller's model
    seed: int = 0                    # seeds q(0) = q_des(0) + initial_error * U(0,1)^n
    initial_error: float = 0.05      # rad
    duration: float = 24.0           # simulated time, s
    trajectory_duration: float = 20.0  # the desired motion, s (then it holds)
    log_period: float = 0.01         # s between logged samples
    simulator_config: SimulatorConfig = field(default_factory=_default_simulator)
    plant_config: MultibodyPlantConfig = field(default_factory=default_plant_config)

    def validate(self):
        """Raise ConfigError naming the first bad field; returns self."""
        if not isinstance(self.controller, CONTROLLERS) and not hasattr(self.controller,
                                                                         "add_to"):
            raise ConfigError(f"controller: {self.controller!r} is not a controller; choose "
                              + ", ".join(f"!{c.__name__}" for c in CONTROLLERS))
        self.controller.validate("controller")
        if self.hardware is not None:
            self.hardware.validate("hardware")
            self._validate_rates()
        if self.world not in WORLDS:
            raise ConfigError(f"world: {self.world!r} is invalid; choose one of "
                              f"{', '.join(WORLDS)}")
        self.grasp.validate("grasp")
        if self.world == "contact" and not self.plant_config.time_step:
            raise ConfigError("plant_config.time_step: 0.0 is invalid for world: contact; the "
                              "contact world is a discrete plant (SAP), e.g. 0.001")
        self.plant.validate("plant")
        self.controller_model.validate("controller_model")
        check_number("seed", self.seed, 0, low_open=False, integer=True)
        check_number("initial_error", self.initial_error, 0.0, 0.5, low_open=False)
        check_number("duration", self.duration, 0.0, 3600.0)
        check_number("trajectory_duration", self.trajectory_duration, 0.0, 3600.0)
        check_number("log_period", self.log_period, 0.0, self.duration / 2)
        self._validate_simulator()
        self._validate_plant_config()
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
        from pydrake.common.yaml import yaml_load
        if isinstance(self.controller, CONTROLLERS):
            return yaml_load(data=dump_scenario(self))
        # A controller from outside the package: recorded, though no file can select it.
        c = self.controller
        d = yaml_load(data=dump_scenario(dataclasses.replace(self, controller=Nash())))
        d["controller"] = {"_tag": f"!{type(c).__name__}",
                           **(dataclasses.asdict(c) if dataclasses.is_dataclass(c) else {})}
        return d


# Keys of the earlier flat scenario layout, and where each now lives.
_MOVED = {
    "preset": "controller: !Nash {preset: ...}", "alpha": "controller: !Nash {alpha: ...}",
    "n_players": "controller: !Nash {n_players: ...}",
    "horizon": "controller: !Nash {horizon: ...}", "weights": "controller: !Nash {weights: ...}",
    "integrator": "simulator_config: {integration_scheme: ...}",
    "accuracy": "simulator_config: {accuracy: ...}",
    "max_step": "simulator_config: {max_step_size: ...}",
    "saturate": "hardware: {saturation: true}",
}


def _refuse_old_layout(text, name):
    """ConfigError naming the new key for a file written for the earlier layout."""
    import yaml
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return
    if not isinstance(data, dict):
        return
    for key, where in _MOVED.items():
        if key in data:
            raise ConfigError(f"{name}: field '{key}' has moved: write {where}")
    ctrl = data.get("controller")
    if isinstance(ctrl, dict) and ctrl and set(ctrl) <= {"mass_scale", "payload_kg"}:
        raise ConfigError(f"{name}: field 'controller' now selects the controller (!Nash, "
                          "!InverseDynamicsPD, ...); the controller's model of the arm is "
                          "'controller_model: {mass_scale: ..., payload_kg: ...}'")


def load_scenario(filename, base=None):
    """A validated Scenario from a YAML file; fields absent keep `base`'s values."""
    return load_scenario_text(read_text(filename), f"config {filename}", base)


def load_scenario_text(text, name="config", base=None):
    """A validated Scenario from YAML text; `name` says where it came from in errors."""
    _refuse_old_layout(text, name)
    cfg = load_typed(Scenario, text, base or Scenario(), name)
    return cfg.validate()


def dump_scenario(scenario):
    """The scenario as YAML (reload it with load_scenario)."""
    if isinstance(scenario.controller, CONTROLLERS):
        return dump_typed(scenario)
    import yaml
    return (f"# controller {type(scenario.controller).__name__} is not one of the package's; "
            "this file records the run but cannot be loaded as is\n"
            + yaml.safe_dump(scenario.as_dict(), sort_keys=False))

