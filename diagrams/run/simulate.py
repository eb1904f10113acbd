"""Run a closed loop: Drake's Simulator with the scenario's SimulatorConfig, a monitor
that stops a run leaving the joint limits or diverging, and the logs as arrays."""

from __future__ import annotations

import dataclasses
import time
import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from baxter_nash.analysis import running_costs

from baxter_nash.diagrams.loop.closed_loop import ClosedLoop, build_closed_loop
from baxter_nash.diagrams.hardware import Hardware
from baxter_nash.diagrams.scenario import Scenario

SERIES_MEANINGS = {
    "t": "time [s]",
    "q": "true joint positions of the simulated arm [rad]",
    "v": "true joint velocities of the simulated arm [rad/s]",
    "q_des": "desired positions [rad]", "v_des": "desired velocities [rad/s]",
    "e": "the controller's error [e1; e2] from what it measures (on the twin: measured)",
    "tau": "the controller's torque command [N m]",
    "J": "the players' running costs J_i(t), from the controller's error",
    "q_measured": "measured positions, what the controller saw (encoders, noise, latency) [rad]",
    "v_measured": "measured velocity estimate, what the controller saw [rad/s]",
    "tau_held": "the command as the joints receive it (hold, latency) [N m]",
    "tau_demanded": "the held command plus the robot's gravity compensation [N m]",
    "tau_applied": "the torque that reaches the arm (saturated, lagged): true [N m]",
    "tau_friction": "true joint friction on the arm [N m]",
    "block_state": "true block pose and velocity (quaternion, position, spatial velocity)",
    "finger_state": "true finger positions and velocities",
    "contact_record": "deepest finger penetration [m], first obstacle contact time [s] "
                      "(-1: none), deepest penetration [m], so far",
}


def meaning_of(name):
    if name in SERIES_MEANINGS:
        return SERIES_MEANINGS[name]
    if name[:1] == "u" and name[1:].isdigit():
        return f"player {name[1:]}'s control u_{name[1:]}, from the controller's error"
    return ""


LIMIT_MARGIN_RAD = 1e-3     # a joint this far past its limit has left it
DIVERGED_SPEED = 10.0       # |v| above this many times the velocity limit: diverged


@dataclass
class RunStatus:
    """How a run ended: "ok", "left_joint_limits" or "diverged" (when, which joint)."""

    status: str = "ok"
    time_s: typing.Optional[float] = None
    joint: typing.Optional[str] = None
    detail: str = ""

    @property
    def ok(self):
        return self.status == "ok"

    def as_dict(self):
        return dict(status=self.status, time_s=self.time_s, joint=self.joint, detail=self.detail)


@dataclass
class SimulationResult:
    """The logged run. q, v: the simulated arm; q_des, v_des: the desired trajectory at
    the same times; series: every other logged quantity by name (tau, e, u1..uN,
    tau_demanded, tau_applied, ...); J: the players' running costs (game controllers)."""

    scenario: Scenario
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_des: np.ndarray
    v_des: np.ndarray
    series: dict
    status: RunStatus
    wall_time_s: float
    loop: ClosedLoop = field(repr=False)
    J: typing.Optional[np.ndarray] = None
    metrics: dict = field(default_factory=dict)
    ideal: typing.Optional["SimulationResult"] = field(default=None, repr=False)

    @property
    def e1(self):
        """The true tracking error q_des - q (eq. (2))."""
        return self.q_des - self.q

    @property
    def tau(self):
        return self.series["tau"]

    @property
    def u(self):
        return [self.series[f"u{i + 1}"] for i in range(self.n_players)]

    @property
    def n_players(self):
        setup = self.loop.controller.setup
        return setup.lq_game.N if setup is not None else 0

    def timeseries(self):
        """Every logged array by name (README lists them); on the twin also what the
        controller saw (q_measured, v_measured) and what the arm got (tau_applied); and
        `meanings`, rows [name, what it is: true (the simulated arm) or measured]."""
        series = dict(self.series)
        n = self.q.shape[1]
        measured = series.pop("measured_state", None)
        d = dict(t=self.t, q=self.q, v=self.v, q_des=self.q_des, v_des=self.v_des, **series)
        if measured is not None:
            d["q_measured"], d["v_measured"] = measured[:, :n], measured[:, n:]
        if self.J is not None:
            d["J"] = self.J
        d["meanings"] = np.array([[k, meaning_of(k)] for k in d], dtype=str)
        return d


def make_simulator(loop: ClosedLoop, x0=None):
    """A Simulator of the loop from x0 (default: the scenario's initial state), its
    random sources seeded from the scenario's seed and its sensors at rest at x0."""
    sim = Simulator(loop.diagram)
    ApplySimulatorConfig(loop.scenario.simulator_config, sim)
    ctx = sim.get_mutable_context()
    loop.diagram.SetRandomContext(ctx, RandomGenerator(loop.scenario.seed))
    loop.set_initial_state(ctx, x0)
    return sim


CHECK_PERIOD = 0.25         # s of simulated time between checks of the limits


class LimitsCheck:
    """Whether the arm has left its limits or diverged, checked every CHECK_PERIOD on
    the state logged since the last check and on the state reached.

    The arm leaves its limits LIMIT_MARGIN_RAD past them; it has diverged when a speed
    exceeds DIVERGED_SPEED times its limit or the state is not finite. Checking the
    logged samples finds the first one outside, at the log's resolution; a run is then
    stopped at the end of that period and its logs end at that sample. Checking a
    stretch at a time costs a few Python calls a period where a per-step monitor would
    cost one a step (24,000 in a 1 kHz run, a tenth of its time)."""

    def __init__(self, loop):
        lim = loop.limits
        self.lower = lim["lower"] - LIMIT_MARGIN_RAD
        self.upper = lim["upper"] + LIMIT_MARGIN_RAD
        self.speed = DIVERGED_SPEED * lim["velocity"]
        self.bounds = lim
        self.loop = loop
        self.checked = 0                      # log samples already checked
        self.status = RunStatus()
        low = np.concatenate([self.lower, -self.speed])
        high = np.concatenate([self.upper, self.speed])
        self.middle, self.half_width = (high + low) / 2, (high - low) / 2

    def departure(self, t, X):
        """The first row of X (states at times t) outside, as a RunStatus, or None."""
        if not len(X):
            return None                       # a last stretch shorter than a log period
        if np.maximum.reduce(np.abs(X - self.middle) - self.half_width, axis=None) <= 0.0:
            return None                       # the usual case, in three operations
        n = self.loop.n
        q, v = X[:, :n], X[:, n:]
        fast = ~np.isfinite(v) | (np.abs(v) > self.speed) | ~np.isfinite(q)
        out = fast | (q < self.lower) | (q > self.upper)
        r = int(np.flatnonzero(out.any(axis=1))[0])     # one exists: the bound test failed
        names = self.loop.scenario.arm_description.short_names
        if fast[r].any():
            k = int(np.argmax(fast[r]))
            return RunStatus("diverged", float(t[r]), names[k],
                             f"joint speed {v[r, k]:.3g} rad/s, over {DIVERGED_SPEED:g} "
                             "times its limit")
        k = int(np.argmax(out[r]))
        return RunStatus("left_joint_limits", float(t[r]), names[k],
                         f"{names[k]} at {q[r, k]:.4f} rad, limits "
                         f"[{self.bounds['lower'][k]:.4f}, {self.bounds['upper'][k]:.4f}]")

    def __call__(self, context):
        """Check the period just simulated; True when the run must stop."""
        return self.logged(context) or self.reached(context)

    def logged(self, context):
        """Check the samples logged since the last check; True at a departure."""
        logger = self.loop.loggers.get("state")
        if logger is not None:
            log = logger.FindLog(context)
            t, X = log.sample_times()[self.checked:], log.data()[:, self.checked:].T
            self.checked += len(t)
            found = self.departure(t, X)
            if found is not None:
                self.status = found
                return True
        return False

    def reached(self, context):
        """Check the state reached; True at a departure (then logged, where the loop's
        outputs can still be computed)."""
        plant = self.loop.plant
        x = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context), self.loop.arm)
        found = self.departure([context.get_time()], x[None, :])
        if found is None:
            return False
        self.status = found
        try:
            self.loop.diagram.ForcedPublish(context)        # the logs end at the stop
        except RuntimeError:                                # e.g. a torque already NaN
            pass
        return True


def check_times(duration, log_period):
    """The ends of the checked periods, then `duration`: whole multiples of the log
    period about CHECK_PERIOD apart, computed as Drake computes its periodic event
    times (k times the period) so that they add no integration step; with a log period
    longer than CHECK_PERIOD, every CHECK_PERIOD (a binary fraction: multiples of it
    hit the log's instants exactly)."""
    period = log_period if log_period <= CHECK_PERIOD else CHECK_PERIOD
    every = max(1, round(CHECK_PERIOD / period))
    k = np.arange(every, int(duration / period) + 1, every)
    ends = k * period
    return np.append(ends[ends < duration], duration)


def advance_checked(sim, duration, check, log_period, progress=None):
    """Advance to `duration` a checked period at a time (`check_times`), stopping when
    check(context) says so; progress(t, duration) about every simulated second."""
    ends = check_times(duration, log_period)
    reported = 0.0
    for t in ends:
        sim.AdvanceTo(float(t))
        if check(sim.get_context()):
            return
        if progress is not None and (t - reported >= 1.0 - 1e-9 or t == duration):
            progress(float(t), duration)
            reported = float(t)


class SimulationError(RuntimeError):
    """Drake's simulator failed; the message names the time and the likely field."""


STIFF_DAMPING_SCALE = 20.0   # the largest plant.damping_scale the default integrator takes


def _failure(scenario, sim, exc):
    s = scenario.simulator_config
    discrete = scenario.plant_config.time_step and not sim.get_context().num_continuous_states()
    fields = (f"plant_config.time_step ({scenario.plant_config.time_step:g})" if discrete
              else f"simulator_config.accuracy ({s.accuracy:g}), max_step_size "
                   f"({s.max_step_size:g}) or integration_scheme ({s.integration_scheme})")
    if not discrete and scenario.plant.damping_scale > STIFF_DAMPING_SCALE:
        fields = (f"plant.damping_scale ({scenario.plant.damping_scale:g}: joint damping this "
                  f"stiff defeats the integrator; at most {STIFF_DAMPING_SCALE:g} with the "
                  "default simulator_config, or a discrete plant, plant_config.time_step)")
    return (f"the simulation failed at t = {sim.get_context().get_time():.4g} s: "
            f"{str(exc).strip().splitlines()[0]}; the likely field: {fields}")


def _logged(loop, ctx, until=None):
    """The logs' times and data, up to `until` when given (where a run was stopped); a
    forced final sample at an instant already logged is dropped."""
    logs = {name: lg.FindLog(ctx) for name, lg in loop.loggers.items()}
    t = logs["state"].sample_times()
    keep = np.concatenate([[True], np.diff(t) > 0]) if len(t) else np.zeros(0, dtype=bool)
    if until is not None:
        keep &= t <= until
    return t[keep], {name: log.data().T[keep] for name, log in logs.items()}


def run_loop(loop: ClosedLoop, progress=None):
    """Simulate a built loop for its scenario's duration; the SimulationResult (metrics
    not yet computed, see diagrams.run.metrics)."""
    sim = make_simulator(loop)
    check = LimitsCheck(loop)
    from baxter_nash.diagrams.loop.replay import Visualization, start_recording
    if isinstance(loop.visualization, Visualization):
        start_recording(loop.visualization)
    sim.Initialize()
    wall0 = time.perf_counter()
    try:
        advance_checked(sim, loop.scenario.duration, check, loop.scenario.log_period,
                        progress)
    except RuntimeError as exc:
        # Only the logged states were accepted by the simulator (a failed step may leave
        # a trial state in the context): a run they show outside failed by leaving them.
        if not check.logged(sim.get_context()):
            raise SimulationError(_failure(loop.scenario, sim, exc)) from None
    wall = time.perf_counter() - wall0
    status = check.status
    t, data = _logged(loop, sim.get_context(), None if status.ok else status.time_s)
    n = loop.n
    state = data.pop("state")
    q_des, v_des, _ = loop.trajectory.sample(t)
    result = SimulationResult(scenario=loop.scenario, t=t, q=state[:, :n], v=state[:, n:],
                              q_des=q_des, v_des=v_des, series=data,
                              status=status, wall_time_s=wall, loop=loop)
    setup = loop.controller.setup
    if setup is not None and len(t) >= 3:
        result.J = running_costs(t, setup.lq_game.Q, setup.lq_game.R, data["e"], result.u)
    return result


def simulate(scenario: Scenario, meshcat=None, progress=None, plan=None):
    """Build and run the scenario; returns a SimulationResult with its metrics.

    progress: optional callable(t, duration) called about every simulated second.
    plan: the scenario's plan when the caller has it (see build_closed_loop).
    """
    from baxter_nash.diagrams.run.metrics import compute_metrics
    loop = build_closed_loop(scenario, meshcat=meshcat, plan=plan)
    result = run_loop(loop, progress)
    result.metrics = compute_metrics(result)
    return result


def ideal_of(scenario: Scenario):
    """The same scenario and seed on the ideal arm: every hardware effect off, the
    simulated arm equal to the controller's model, the world's ideal plant (the paper's
    "simulated": continuous; the contact world keeps its discrete plant)."""
    return dataclasses.replace(scenario, hardware=Hardware(), plant=scenario.controller_model,
                               plant_config=scenario.world.ideal_plant_config(scenario))


def add_ideal_run(result):
    """On the twin, also run the ideal arm; kept as `ideal` and in the metrics under
    "ideal" (nothing on the ideal arm itself). Returns the result."""
    if not result.scenario.hardware.is_ideal:
        result.ideal = simulate(ideal_of(result.scenario))
        result.metrics["ideal"] = {k: v for k, v in result.ideal.metrics.items()
                                   if k not in ("config", "versions", "schema")}
    return result


def simulate_with_ideal(scenario: Scenario, meshcat=None, progress=None):
    """simulate(), and on the twin also the ideal run (`add_ideal_run`)."""
    return add_ideal_run(simulate(scenario, meshcat=meshcat, progress=progress))
