"""A campaign: one base scenario, the controllers to run on it, and the varied fields.

    base: example.yaml              # a scenario file (relative to this file) or inline
    controllers: [!Nash {}, !NashIntegral {}]   # empty: the base's own controller
    samples: 100                    # random draws per grid point
    seed: 2020                      # the campaign's one seed
    vary:
      - {field: plant.mass_scale, distribution: !Uniform {low: 0.8, high: 1.2}}
      - {field: plant.payload_kg, grid: {start: 0.0, stop: 2.0, num: 5}}
      - {field: initial_error, values: [0.02, 0.05]}

The runs are every point of the grids' and lists' product, times `samples` draws of
the distributions, times the controllers. Run `index` is
`(point * samples + sample) * len(controllers) + controller`, and its scenario depends
only on the campaign and the index: the draws of sample `s` come from the generator
seeded (seed, s), the same at every grid point and for every controller (common random
numbers), and with `reseed: true` the scenario's own seed (initial error, link
perturbation, sensor noise) is drawn there too.
"""

import copy
import dataclasses
import itertools
import math
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from baxter_nash.diagrams.config.validators import check_bool, check_integer
from baxter_nash.diagrams.controllers import Controller, label_of
from baxter_nash.diagrams.scenario import Scenario, load_scenario, load_scenario_text
from baxter_nash.diagrams.config.yaml_schema import (ConfigError, check_node, dump_typed,
                                                     load_typed, read_text)

SEED_MAX = 2**31 - 1
RUNS_MAX = 1_000_000


@dataclass
class Uniform:
    """Uniform on [low, high)."""

    low: float = 0.0
    high: float = 1.0

    def check(self, name):
        if not self.low < self.high:
            raise ConfigError(f"{name}: !Uniform low {self.low:g} must be below high "
                              f"{self.high:g}")

    def draw(self, rng):
        return float(rng.uniform(self.low, self.high))


@dataclass
class Normal:
    """Gaussian with this mean and standard deviation."""

    mean: float = 0.0
    std: float = 1.0

    def check(self, name):
        if not self.std > 0:
            raise ConfigError(f"{name}: !Normal std {self.std:g} must be positive")

    def draw(self, rng):
        return float(rng.normal(self.mean, self.std))


@dataclass
class LogUniform:
    """log(value) uniform on [log low, log high)."""

    low: float = 0.1
    high: float = 1.0

    def check(self, name):
        if not 0 < self.low < self.high:
            raise ConfigError(f"{name}: !LogUniform needs 0 < low < high, got low {self.low:g}, "
                              f"high {self.high:g}")

    def draw(self, rng):
        return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))


Distribution = typing.Union[Uniform, Normal, LogUniform]


@dataclass
class Grid:
    """`num` evenly spaced values from start to stop (inclusive; geometric with log)."""

    start: float = 0.0
    stop: float = 1.0
    num: int = 2
    log: bool = False

    def values(self, name):
        if self.num < 1:
            raise ConfigError(f"{name}.num: {self.num} is an empty grid; give at least 1")
        if self.log and not (self.start > 0 and self.stop > 0):
            raise ConfigError(f"{name}: a log grid needs positive start and stop, got "
                              f"{self.start:g}, {self.stop:g}")
        space = np.geomspace if self.log else np.linspace
        return [float(v) for v in space(self.start, self.stop, self.num)]


@dataclass
class Varied:
    """One varied field: a dotted path into the scenario (`plant.mass_scale`,
    `hardware.command_latency_s`, `hardware.coulomb_friction_nm[2]`, `controller.alpha`)
    and exactly one of values, grid or distribution."""

    field: str = ""
    values: typing.Optional[list[float]] = None
    grid: typing.Optional[Grid] = None
    distribution: typing.Optional[Distribution] = None


@dataclass
class Campaign:
    """See the module docstring and README, "Campaigns"."""

    base: Scenario = field(default_factory=Scenario)
    controllers: list[Controller] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)
    vary: list[Varied] = field(default_factory=list)
    samples: int = 1
    seed: int = 0
    reseed: bool = True
    tolerance_rad: float = 0.05      # a run "within tolerance" ends closer than this
    map: list[str] = field(default_factory=list)   # the robustness map's two axes


@dataclass
class Run:
    """One run of a campaign: its index, where it sits, and its full scenario."""

    index: int
    controller: int
    label: str
    point: int
    sample: int
    values: dict                     # varied field -> value (and "seed" when reseeded)
    scenario: Scenario


_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def _parts(path):
    parts = []
    for text in path.split("."):
        m = _PART.match(text)
        if m is None:
            raise ConfigError(f"vary.field: {path!r} is not a field path; write names joined "
                              "by dots, e.g. plant.mass_scale or hardware.backlash_rad[0]")
        parts.append((m.group(1), None if m.group(2) is None else int(m.group(2))))
    return parts


def _child(obj, name, index, path):
    if dataclasses.is_dataclass(obj):
        names = [f.name for f in dataclasses.fields(obj)]
    else:
        names = [n for n in dir(obj) if not n.startswith("_") and not callable(getattr(obj, n))]
    if obj is None:
        raise KeyError(f"{path}: the field holding '{name}' is empty (null) in the base "
                       "scenario; give it in base: first")
    if name not in names:
        raise KeyError(f"{path}: {type(obj).__name__} has no field '{name}'")
    value = getattr(obj, name)
    if index is not None:
        if not isinstance(value, list) or index >= len(value):
            size = len(value) if isinstance(value, list) else "no"
            raise KeyError(f"{path}: '{name}' has {size} elements, no [{index}]")
        value = value[index]
    return value


def get_path(obj, path):
    """The value at a dotted path (KeyError naming what is missing)."""
    for name, index in _parts(path):
        obj = _child(obj, name, index, path)
    return obj


def _with(obj, name, value):
    if dataclasses.is_dataclass(obj):
        return dataclasses.replace(obj, **{name: value})
    new = copy.deepcopy(obj)        # a Drake config (SimulatorConfig, MultibodyPlantConfig)
    setattr(new, name, value)
    return new


def set_path(obj, path, value):
    """A copy of obj with the value at the dotted path replaced."""
    (name, index), rest = _parts(path)[0], path.partition(".")[2]
    child = getattr(obj, name)
    if index is not None:
        items = list(child)
        items[index] = set_path(items[index], rest, value) if rest else value
        return _with(obj, name, items)
    return _with(obj, name, set_path(child, rest, value) if rest else value)


def with_values(scenario, values):
    """The scenario with each varied field (dotted path -> number) set, an integer
    field rounded; not yet validated."""
    for name, value in values.items():
        current = get_path(scenario, name)
        scenario = set_path(scenario, name, int(round(value)) if isinstance(current, int)
                            and not isinstance(current, bool) else float(value))
    return scenario


class CampaignPlan:
    """A validated campaign, expanded: the grid points, the draws, and every run."""

    def __init__(self, campaign: Campaign, source="campaign"):
        self.campaign = campaign
        self.source = source
        self.controllers = list(campaign.controllers) or [campaign.base.controller]
        self.labels = list(campaign.labels) or _default_labels(self.controllers)
        self._check()
        fixed = [v for v in campaign.vary if v.distribution is None]
        self.fixed_fields = [v.field for v in fixed]
        self.random_fields = [v.field for v in campaign.vary if v.distribution is not None]
        self.points = list(itertools.product(*[self._values(v) for v in fixed]))
        self.size = len(self.points) * campaign.samples * len(self.controllers)
        if self.size > RUNS_MAX:
            raise ConfigError(f"samples: the campaign has {self.size} runs, more than "
                              f"{RUNS_MAX}; split it or fewer samples")
        self._runs = [self.run(i) for i in range(self.size)]   # every scenario validated

    @property
    def varied_fields(self):
        return [v.field for v in self.campaign.vary] + (["seed"] if self.campaign.reseed else [])

    def _check(self):
        c = self.campaign
        check_integer("samples", c.samples, 1, 10**7)
        check_integer("seed", c.seed, 0, SEED_MAX)
        check_bool("reseed", c.reseed)
        if not (isinstance(c.tolerance_rad, (int, float)) and c.tolerance_rad > 0):
            raise ConfigError(f"tolerance_rad: {c.tolerance_rad!r} must be a positive number")
        if c.labels and len(c.labels) != len(self.controllers):
            raise ConfigError(f"labels: {len(c.labels)} labels for {len(self.controllers)} "
                              "controllers; give one per controller, or none")
        if len(set(self.labels)) != len(self.labels):
            raise ConfigError(f"labels: {self.labels} are not distinct; name each controller "
                              "(labels: [...])")
        c.base.validate()
        for k, ctrl in enumerate(self.controllers):
            ctrl.validate(f"controllers[{k}]", c.base.n_joints)
        seen = set()
        for k, v in enumerate(c.vary):
            self._check_varied(k, v)
            if v.field in seen:
                raise ConfigError(f"vary[{k}].field: {v.field} is varied twice; vary each "
                                  "field once")
            seen.add(v.field)
        if c.reseed and "seed" in seen:
            raise ConfigError("vary: field 'seed' is varied while reseed: true draws it; set "
                              "reseed: false to give the seeds yourself")
        no_draws = not any(v.distribution for v in c.vary) and not c.reseed
        if c.samples > 1 and no_draws:
            raise ConfigError(f"samples: {c.samples} samples of a campaign without "
                              "distributions or reseed would be identical runs; set samples: "
                              "1 or reseed: true")
        for k, name in enumerate(c.map):
            if name not in seen:
                raise ConfigError(f"map[{k}]: {name!r} is not a varied field; choose from "
                                  + ", ".join(sorted(seen)))
        if c.map and len(c.map) != 2:
            raise ConfigError(f"map: {c.map} must name two varied fields (x and y)")

    def _check_varied(self, k, v):
        name = f"vary[{k}]"
        given = [n for n in ("values", "grid", "distribution") if getattr(v, n) is not None]
        if len(given) != 1:
            raise ConfigError(f"{name}: give exactly one of values, grid or distribution "
                              f"(got {', '.join(given) or 'none'})")
        if not v.field:
            raise ConfigError(f"{name}.field: missing; name the varied scenario field")
        for ctrl in (self.controllers if v.field.startswith("controller.") else [None]):
            base = self.campaign.base if ctrl is None else \
                dataclasses.replace(self.campaign.base, controller=ctrl)
            try:
                current = get_path(base, v.field)
            except KeyError as exc:
                raise ConfigError(f"{name}.field: {exc.args[0]}; the field does not exist in "
                                  "the base scenario" + ("" if ctrl is None else
                                                         f" with {type(ctrl).__name__}")) from None
            if isinstance(current, bool) or not isinstance(current, (int, float)):
                raise ConfigError(f"{name}.field: {v.field} is a {type(current).__name__}, "
                                  "not a number; only numeric fields can be varied")
            if isinstance(current, int) and (v.distribution is not None or any(
                    not float(x).is_integer() for x in self._values(v))):
                raise ConfigError(f"{name}: {v.field} is an integer field; give integer "
                                  "values: [...] or grid: points")
        if v.values is not None and not v.values:
            raise ConfigError(f"{name}.values: the list is empty; give at least one value")
        if v.grid is not None:
            v.grid.values(f"{name}.grid")
        if v.distribution is not None:
            v.distribution.check(f"{name}.distribution")

    def _values(self, v):
        return list(v.values) if v.values is not None else v.grid.values("grid")

    def draws(self, sample):
        """The distribution fields' values (and the scenario seed) of one sample."""
        rng = np.random.default_rng([self.campaign.seed, sample])
        values = {v.field: v.distribution.draw(rng) for v in self.campaign.vary
                  if v.distribution is not None}
        if self.campaign.reseed:
            values["seed"] = int(rng.integers(SEED_MAX))
        return values

    def run(self, index):
        """Run `index` (0 <= index < size) with its full, validated scenario."""
        if not (isinstance(index, int) and 0 <= index < self.size):
            raise ConfigError(f"--run: {index!r} is not a run of this campaign; give 0 to "
                              f"{self.size - 1}")
        n_ctrl, samples = len(self.controllers), self.campaign.samples
        controller, rest = index % n_ctrl, index // n_ctrl
        sample, point = rest % samples, rest // samples
        values = dict(zip(self.fixed_fields, self.points[point]))
        values.update(self.draws(sample))
        scenario = with_values(self.base_of(controller), values)
        try:
            scenario.validate()
        except ConfigError as exc:
            shown = ", ".join(f"{k} = {v}" if isinstance(v, int) else f"{k} = {v:.6g}"
                              for k, v in values.items())
            raise ConfigError(f"run {index} ({shown}): {exc}; narrow the varied "
                              "range") from None
        return Run(index, controller, self.labels[controller], point, sample, values, scenario)

    def runs(self):
        return list(self._runs)

    def base_of(self, controller):
        """The base scenario with controller `controller` (an index of the list)."""
        return dataclasses.replace(self.campaign.base, controller=self.controllers[controller])

    def command(self, index, campaign_file, out_dir):
        return (f"baxter-nash campaign {campaign_file} --run {index} --out "
                f"{str(out_dir).rstrip('/')}-run-{index}")


def _default_labels(controllers):
    names = [label_of(c) for c in controllers]
    if len(set(names)) == len(names):
        return names
    return [f"{n} #{k + 1}" for k, n in enumerate(names)]


def _base_node(root, name):
    """Split the campaign's `base:` off its node tree: (the node or None, the rest)."""
    if not isinstance(root, yaml.MappingNode):
        check_node(Campaign, root, "")
    rest = [(k, v) for k, v in root.value if k.value != "base"]
    base = [v for k, v in root.value if k.value == "base"]
    return (base[0] if base else None), yaml.MappingNode(root.tag, rest, root.start_mark,
                                                         root.end_mark, root.flow_style)


def _load_base(node, filename):
    if node is None:
        return Scenario()
    if isinstance(node, yaml.ScalarNode) and node.tag.endswith(":str"):
        path = Path(node.value)
        path = path if path.is_absolute() else Path(filename).parent / path
        if not path.is_file():
            raise ConfigError(f"base: scenario file not found: {path} (a relative path is "
                              "read from the campaign file's directory)")
        return load_scenario(path)
    check_node(Scenario, node, "base")
    return load_scenario_text(yaml.serialize(node), f"campaign {filename}, base")


def load_campaign(filename):
    """A validated CampaignPlan from a campaign file (ConfigError naming the key)."""
    text = read_text(filename, "campaign")
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        root = None
        load_typed(Campaign, text, Campaign(), f"campaign {filename}")   # names the error
    if root is None:
        raise ConfigError(f"campaign {filename}: empty; give at least base: and vary:")
    base_node, rest = _base_node(root, filename)
    base = _load_base(base_node, filename)
    check_node(Campaign, rest, "")
    campaign = load_typed(Campaign, yaml.serialize(rest), Campaign(base=base),
                          f"campaign {filename}")
    return CampaignPlan(campaign, str(filename))


def dump_campaign(campaign: Campaign):
    """The campaign with its base inline (what the output directory keeps)."""
    return dump_typed(campaign)
