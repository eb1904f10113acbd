"""The scenario configuration: one dataclass, loadable from YAML with Drake's yaml_load_typed."""

import dataclasses
import math
import typing
from dataclasses import dataclass, field

import numpy as np

from analysis import presets

INTEGRATORS = ("runge_kutta2", "runge_kutta3", "runge_kutta5", "radau3", "bogacki_shampine3",
               "implicit_euler", "semi_explicit_euler", "velocity_implicit_euler")


class ConfigError(ValueError):
    """A scenario field is invalid; the message names the field, the value and the fix."""


@dataclass
class ModelConfig:
    """How a Baxter model departs from the manufacturer's figures."""

    mass_scale: float = 1.0     # every link's mass and inertia times this
    payload_kg: float = 0.0     # a sphere of this mass welded at the gripper point


@dataclass
class GameWeights:
    """Two-player weights in the paper's block form (15), replacing the preset's.

    Per-joint diagonals (7 values each) of Q = [[Q11, Q12], [Q12, Q22]] and
    L = [[L11, L12], [L12, L22]], and scalars r11, r12, r21, r22 for R_ij = r_ij I.
    """

    q11: typing.List[float] = field(default_factory=lambda: [7.0, 9.0, 7.0, 10.0, 5.0, 8.0, 5.0])
    q12: typing.List[float] = field(default_factory=lambda: [6.0] * 7)
    q22: typing.List[float] = field(default_factory=lambda: [3.5, 4.5, 3.5, 5.0, 2.5, 4.0, 2.5])
    l11: typing.List[float] = field(default_factory=lambda: [7.0, 9.0, 70.0, 15.0, 25.0, 80.0, 25.0])
    l12: typing.List[float] = field(default_factory=lambda: [2.0] * 7)
    l22: typing.List[float] = field(default_factory=lambda: [3.5, 4.5, 35.0, 7.5, 12.5, 40.0, 12.5])
    r11: float = 10.0
    r12: float = 1.0
    r21: float = 1.0
    r22: float = 7.5
    allow_indefinite: bool = False   # accept an indefinite Q or L (as the paper's Q is)

    def matrices(self):
        """(Q, L, R) as arrays; raises ConfigError naming a malformed field."""
        for name in ("q11", "q12", "q22", "l11", "l12", "l22"):
            v = getattr(self, name)
            if len(v) != 7 or not all(isinstance(x, (int, float)) and math.isfinite(x)
                                      for x in v):
                raise ConfigError(f"weights.{name}: {v!r} is invalid; give 7 finite "
                                  "per-joint values")
        d = np.diag
        Q = np.block([[d(self.q11), d(self.q12)], [d(self.q12), d(self.q22)]])
        L = np.block([[d(self.l11), d(self.l12)], [d(self.l12), d(self.l22)]])
        I = np.eye(7)
        R = [[self.r11 * I, self.r12 * I], [self.r21 * I, self.r22 * I]]
        return Q, L, R


@dataclass
class ScenarioConfig:
    """The pick-and-place run. See README for every field."""

    preset: str = "paper"            # "paper" (verbatim weights) or "default" (PSD Q)
    alpha: float = presets.ALPHA     # alpha = this times I (eq. (3))
    n_players: int = 2               # 2, or 3 with the default preset
    horizon: str = "infinite"        # "infinite" (constant K_i) or "finite" (K_i(t), DRE)
    seed: int = 0                    # seeds q(0) = q_des(0) + initial_error * U(0,1)^7
    initial_error: float = 0.05      # rad
    duration: float = 24.0           # simulated time, s
    trajectory_duration: float = 20.0  # the desired motion, s (then it holds)
    integrator: str = "runge_kutta5"
    accuracy: float = 1e-10          # integrator target accuracy
    max_step: float = 0.05           # s
    log_period: float = 0.01         # s between logged samples
    saturate: bool = False           # clip tau at the effort limits
    plant: ModelConfig = field(default_factory=ModelConfig)       # the simulated arm
    controller: ModelConfig = field(default_factory=ModelConfig)  # the controller's model
    weights: typing.Optional[GameWeights] = None  # custom two-player weights (else preset)

    def validate(self):
        """Raise ConfigError naming the first bad field; returns self."""
        def fail(name, value, fix):
            raise ConfigError(f"{name}: {value!r} is invalid; {fix}")

        if self.preset not in presets.PRESETS:
            fail("preset", self.preset, f"choose one of {', '.join(presets.PRESETS)}")
        if isinstance(self.alpha, bool) or not isinstance(self.alpha, (int, float)) \
                or not math.isfinite(self.alpha) or self.alpha <= 0:
            fail("alpha", self.alpha, "alpha must be a positive number (alpha I is then "
                 "symmetric positive definite), e.g. 1.0")
        if isinstance(self.n_players, bool) or not isinstance(self.n_players, (int, np.integer)) \
                or self.n_players not in (2, 3):
            fail("n_players", self.n_players, "use 2, or 3 with preset 'default'")
        if self.n_players == 3 and self.preset != "default":
            fail("n_players", self.n_players, "3 players exist only for preset 'default'")
        if self.weights is not None:
            if self.n_players != 2:
                fail("n_players", self.n_players, "custom weights are for two players")
            self.weights.matrices()
        if self.horizon not in ("infinite", "finite"):
            fail("horizon", self.horizon, "use 'infinite' or 'finite'")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            fail("seed", self.seed, "the seed must be a non-negative integer")
        for name in ("duration", "trajectory_duration", "accuracy", "max_step", "log_period"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                fail(name, v, f"{name} must be a positive number")
        if not (0 <= self.initial_error < 0.5):
            fail("initial_error", self.initial_error, "use a value in [0, 0.5) rad")
        if self.integrator not in INTEGRATORS:
            fail("integrator", self.integrator, f"choose one of {', '.join(INTEGRATORS)}")
        for part in ("plant", "controller"):
            m = getattr(self, part)
            if not (isinstance(m.mass_scale, (int, float)) and math.isfinite(m.mass_scale)
                    and m.mass_scale > 0):
                fail(f"{part}.mass_scale", m.mass_scale, "use a positive factor (1.0: exact)")
            if not (isinstance(m.payload_kg, (int, float)) and math.isfinite(m.payload_kg)
                    and m.payload_kg >= 0):
                fail(f"{part}.payload_kg", m.payload_kg, "use a mass >= 0 kg")
        return self

    @property
    def exact_model(self):
        return self.plant == self.controller

    def as_dict(self):
        return dataclasses.asdict(self)


def _culprit(filename, base):
    """The top-level key of a YAML file whose value fails to load, with the reason."""
    from pydrake.common.yaml import yaml_dump, yaml_load, yaml_load_typed

    data = yaml_load(filename=str(filename))
    if not isinstance(data, dict):
        return None, "the file must be a mapping of field names to values"
    for key, value in data.items():
        try:
            yaml_load_typed(schema=ScenarioConfig, data=yaml_dump({key: value}),
                            defaults=base)
        except (RuntimeError, ValueError, TypeError) as exc:
            return key, str(exc).splitlines()[0]
    return None, None


def load_config(filename, base=None):
    """A ScenarioConfig from YAML (Drake's yaml_load_typed); unknown keys are errors.

    Fields absent from the file keep the values of `base` (default: ScenarioConfig()).
    """
    from pydrake.common.yaml import yaml_load_typed

    base = base or ScenarioConfig()
    try:
        cfg = yaml_load_typed(schema=ScenarioConfig, filename=str(filename), defaults=base)
    except FileNotFoundError:
        raise ConfigError(f"config: file not found: {filename}") from None
    except (RuntimeError, ValueError, TypeError) as exc:
        try:
            key, why = _culprit(filename, base)
        except Exception:          # the YAML itself does not parse
            key, why = None, None
        what = f"field {key!r}: {why}" if key else str(exc).splitlines()[0]
        raise ConfigError(f"config {filename}: {what}") from None
    return cfg.validate()


def dump_config(config):
    from pydrake.common.yaml import yaml_dump_typed
    return yaml_dump_typed(config)
