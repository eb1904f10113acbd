"""What scripts/bench_simulation.py measures: the project's loops against an all-C++
Drake loop on the same plant, trajectory, integrator and scenario.

The all-C++ reference is the simplest loop that computes the same law: a plant of the
same true arm alone (no scene, no SceneGraph), the plan's quintics as a Drake
`PiecewisePolynomial` in a `TrajectorySource`, Drake's `InverseDynamicsController` with
the Nash game's equivalent per-joint gains (it tracks identically, see
InverseDynamicsPD), and optionally logging at the scenario's log period (state, torque,
desired). On the twin's 1 kHz loop the reference samples the same law with a
ZeroOrderHold into the same discrete arm, without the twin's other effects. The contact
main job's reference is its own loop with its Python systems replaced (contact_reference).
"""

import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import ApplyMultibodyPlantConfig, MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.controllers import InverseDynamics, InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Adder, Demultiplexer, LogVectorOutput, MatrixGain,
                                        SharedPointerSystem,
                                        Multiplexer, TrajectorySource, ZeroOrderHold)

from baxter_nash.diagrams.loop.closed_loop import build_closed_loop, initial_state, scenario_plan
from baxter_nash.diagrams.controllers import Nash
from baxter_nash.diagrams.run.simulate import LimitsCheck, advance_checked, make_simulator
from baxter_nash.diagrams.run.allocator import malloc_in_use
from baxter_nash.diagrams.arm import TRUE_ARM_STREAM, add_arm, arm_plant
from baxter_nash.diagrams.studies.contact_reference import paired_main_job
from baxter_nash.diagrams.studies.pairs import paired_figures, require_pairs, settled


@dataclass
class Loop:
    """A diagram to time: the diagram, its plant and arm, and where it starts."""

    diagram: object
    plant: object
    arm: object
    x0: np.ndarray
    torque: object            # the controller's torque output port (of the diagram)
    scenario: object
    closed_loop: object = None
    monitored: bool = False   # simulated as run does: checking the limits (LimitsCheck)


def nash_loop(scenario, log=True, monitored=False):
    """The project's closed loop, as `run` builds it (log=False: without loggers;
    monitored: simulated as `run` does, checking that the arm stays within its limits)."""
    loop = build_closed_loop(scenario, log=log)
    return Loop(loop.diagram, loop.plant, loop.arm, loop.x0,
                loop.diagram.GetOutputPort("torque"), scenario, loop, monitored)


def _matched_gains(scenario):
    game = scenario.controller if isinstance(scenario.controller, Nash) else Nash()
    return game.equivalent_pd(scenario.duration, scenario.arm_description)


def _pd_computed_torque(builder, model, kp, kd, desired_state, vdot_desired, state):
    """tau = ID(q, v, vdot_des + kp (q_des - q) + kd (v_des - v)) from Drake's C++
    primitives (MatrixGain, Adder, InverseDynamics): no continuous state, unlike
    InverseDynamicsController's integral, so a sampled loop stays purely discrete."""
    n = len(kp)
    gains = np.hstack([np.diag(kp), np.diag(kd)])
    pair = builder.AddSystem(Multiplexer([2 * n, 2 * n]))
    pd = builder.AddSystem(MatrixGain(np.hstack([gains, -gains])))
    total = builder.AddSystem(Adder(2, n))
    law = builder.AddSystem(InverseDynamics(model))
    builder.Connect(desired_state, pair.get_input_port(0))
    builder.Connect(state, pair.get_input_port(1))
    builder.Connect(pair.get_output_port(), pd.get_input_port())
    builder.Connect(pd.get_output_port(), total.get_input_port(0))
    builder.Connect(vdot_desired, total.get_input_port(1))
    builder.Connect(state, law.get_input_port_estimated_state())
    builder.Connect(total.get_output_port(), law.get_input_port_desired_acceleration())
    return law.get_output_port_generalized_force()


def cpp_loop(scenario, log=True):
    """The all-C++ reference loop for the scenario (module docstring): Drake's
    InverseDynamicsController on the ideal arm; on a sampled (twin) loop the same law
    from C++ primitives, held by a ZeroOrderHold."""
    plan = scenario_plan(scenario)
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("arm", MultibodyPlant(scenario.plant_config.time_step))
    ApplyMultibodyPlantConfig(scenario.plant_config, plant)
    arm = add_arm(plant, scenario.plant, scenario.seed, TRUE_ARM_STREAM,
                  description=scenario.arm_description)
    plant.Finalize()
    n = plant.num_velocities(arm)
    model, _ = arm_plant(scenario.controller_model, scenario.seed,
                         description=scenario.arm_description)
    SharedPointerSystem.AddToBuilder(builder, model)     # the controllers keep a reference
    kp, kd = _matched_gains(scenario)
    source = builder.AddSystem(TrajectorySource(plan.trajectory.to_piecewise_polynomial(),
                                                output_derivative_order=0))
    split = builder.AddSystem(Demultiplexer([2 * n, n]))
    builder.Connect(source.get_output_port(), split.get_input_port())
    state = plant.get_state_output_port(arm)
    h = scenario.hardware.control_period
    if h:
        torque = _pd_computed_torque(builder, model, kp, kd, split.get_output_port(0),
                                     split.get_output_port(1), state)
        hold = builder.AddSystem(ZeroOrderHold(h, n))
        builder.Connect(torque, hold.get_input_port())
        builder.Connect(hold.get_output_port(), plant.get_actuation_input_port(arm))
    else:
        idc = builder.AddSystem(InverseDynamicsController(
            model, kp=kp, ki=np.zeros(n), kd=kd, has_reference_acceleration=True))
        builder.Connect(split.get_output_port(0), idc.get_input_port_desired_state())
        builder.Connect(split.get_output_port(1), idc.get_input_port_desired_acceleration())
        builder.Connect(state, idc.get_input_port_estimated_state())
        torque = idc.get_output_port_control()
        builder.Connect(torque, plant.get_actuation_input_port(arm))
    if log:
        for port in (state, torque, source.get_output_port()):
            LogVectorOutput(port, builder, scenario.log_period)
    builder.ExportOutput(torque, "torque")
    diagram = builder.Build()
    return Loop(diagram, plant, arm, initial_state(scenario, plan.trajectory),
                diagram.GetOutputPort("torque"), scenario)


def _simulator(loop):
    if loop.closed_loop is not None:
        return make_simulator(loop.closed_loop)
    sim = Simulator(loop.diagram)
    ApplySimulatorConfig(loop.scenario.simulator_config, sim)
    ctx = loop.plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    loop.plant.SetPositionsAndVelocities(ctx, loop.arm, loop.x0)
    return sim


def time_run(loop):
    """Wall time of one run of the loop's scenario, and the integrator's derivative
    evaluations (None for a discrete loop)."""
    sim = _simulator(loop)
    sim.Initialize()
    start = time.perf_counter()
    if loop.monitored:
        advance_checked(sim, loop.scenario.duration, LimitsCheck(loop.closed_loop),
                        loop.scenario.log_period)
    else:
        sim.AdvanceTo(loop.scenario.duration)
    wall = time.perf_counter() - start
    integrator = sim.get_integrator()
    evaluations = integrator.get_num_derivative_evaluations() if \
        loop.diagram.num_continuous_states() else None
    return wall, evaluations


def interleaved(loops, repetitions):
    """{name: [wall times]} with the loops run in turn, `repetitions` rounds, every
    other round in reverse order (so that a steady drift of the machine's speed favours
    no loop of a pair over the rounds)."""
    walls = {name: [] for name in loops}
    evaluations = {}
    for r in range(repetitions):
        order = list(loops.items())
        for name, loop in (reversed(order) if r % 2 else order):
            wall, evals = time_run(loop)
            walls[name].append(wall)
            evaluations[name] = evals
    return walls, evaluations


def summary(walls, duration):
    """Min and median wall time and real-time factor of each loop."""
    return {name: dict(min_s=min(w), median_s=statistics.median(w),
                       rtf_best=duration / min(w), rtf_median=duration / statistics.median(w),
                       repetitions=len(w)) for name, w in walls.items()}


def controller_step_us(loop, samples=2000, seed=0):
    """Median and 90th percentile time (us) to compute the controller's torque, and with
    it every output of the controller, for a new measured state."""
    ctx = loop.diagram.CreateDefaultContext()
    plant_ctx = loop.plant.GetMyMutableContextFromRoot(ctx)
    rng = np.random.default_rng(seed)
    n = loop.plant.num_velocities(loop.arm)
    states = loop.x0 + 0.01 * rng.standard_normal((samples, 2 * n))
    ctx.SetTime(1.0)
    times = np.empty(samples)
    for k, x in enumerate(states):
        start = time.perf_counter_ns()
        loop.plant.SetPositionsAndVelocities(plant_ctx, loop.arm, x)
        loop.torque.Eval(ctx)
        times[k] = time.perf_counter_ns() - start
    return dict(median_us=float(np.median(times)) / 1e3,
                p90_us=float(np.quantile(times, 0.9)) / 1e3)


def build_time_s(scenario, repetitions=5):
    """Median time to build the closed loop with the plan cached."""
    build_closed_loop(scenario)
    times = []
    for _ in range(repetitions):
        start = time.perf_counter()
        build_closed_loop(scenario)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def first_step(config=None):
    """Build the scenario (default: every default), take the first simulator step;
    returns the wall clock (time.time()) at that moment."""
    from baxter_nash.diagrams.scenario import Scenario, load_scenario
    scenario = load_scenario(config) if config else Scenario()
    loop = build_closed_loop(scenario)
    sim = make_simulator(loop)
    sim.Initialize()
    sim.AdvanceTo(1e-3)
    return time.time()


def startup_time_s(config=None):
    """Process start to first step: a fresh Python that imports, builds and steps."""
    code = ("import sys; from baxter_nash.diagrams.studies.performance import first_step; "
            "print(first_step(sys.argv[1] or None))")
    start = time.time()
    out = subprocess.run([sys.executable, "-c", code, config or ""], capture_output=True,
                         text=True, check=True).stdout
    return float(out.strip().splitlines()[-1]) - start


def loop_timings(ideal, twin, repetitions=5, beside=None):
    """The loops timed interleaved: (their summary with evaluation counts, the loops,
    their wall times by round); `beside`, a second ideal scenario whose run and C++
    loop are timed too. A run is timed next to the C++ loop it is compared with."""
    extra = {} if beside is None else {"beside_nash_run": nash_loop(beside, monitored=True),
                                       "beside_cpp_logged": cpp_loop(beside)}
    loops = {"ideal_nash_logged": nash_loop(ideal), "ideal_cpp_logged": cpp_loop(ideal),
             "ideal_nash_run": nash_loop(ideal, monitored=True),    # beside its reference
             "ideal_nash_unlogged": nash_loop(ideal, log=False),
             "ideal_cpp_unlogged": cpp_loop(ideal, log=False),
             "twin_nash_logged": nash_loop(twin), "twin_cpp_logged": cpp_loop(twin),
             "twin_nash_run": nash_loop(twin, monitored=True), **extra}
    walls, evaluations = interleaved(loops, repetitions)
    timings = summary(walls, ideal.duration)
    for name, evals in evaluations.items():
        timings[name]["derivative_evaluations"] = evals
        if evals:
            timings[name]["us_per_evaluation"] = 1e6 * timings[name]["min_s"] / evals
    return timings, loops, walls


def paired_ratios(walls, a, b):
    """Round by round, loop b's wall time over loop a's in the same round (the two run
    next to each other: `loop_timings` orders them so), which the machine's drift between
    rounds does not enter as it enters a ratio of two minimums."""
    return [wb / wa for wa, wb in zip(walls[a], walls[b])]


def paired_ratio(walls, a, b):
    """The median over the rounds of `paired_ratios`."""
    return statistics.median(paired_ratios(walls, a, b))


TARGETS = {   # issue 25: (figure, at least or at most, bound)
    "run_over_simplest_cpp": ("at least", 0.9),
    "nash_solve_over_lqr": ("at most", 5.0),
    "nash_solve_max_ms_two_busy_processes": ("at most", 20.0),
    "contact_main_job_real_time_factor": ("at least", 4.0),
    "campaign_overhead_fraction_of_bare_run": ("at most", 0.10),
    "campaign_parallel_efficiency_two_workers": ("at least", 0.9),
}


def verdicts(figures, pairs=None):
    """Each target's measured figure, its bound and whether it holds. Where the figure is
    the worst median of pairs (`pairs`: {target: [paired_figures of each]}, from
    `headline_pairs`), also each figure's median interval (in that order), the least
    confidence of the intervals, and whether they settle the verdict (pairs.settled);
    else these are None."""
    out = {}
    for name, (kind, bound) in TARGETS.items():
        value = figures.get(name)
        holds = None if value is None else (value >= bound if kind == "at least"
                                            else value <= bound)
        out[name] = {"measured": value, "target": f"{kind} {bound:g}", "holds": holds,
                     **_settled(holds, kind, bound, (pairs or {}).get(name))}
    return out


def verdict_lines(targets):
    """One line a target (`verdicts`): its figure, its bound, whether it holds and, where it
    is measured in pairs, whether they settle that."""
    lines = []
    for name, v in targets.items():
        if v["measured"] is None:
            lines.append(f"{name}: not measured ({v['target']})")
            continue
        verdict = "holds" if v["holds"] else "misses"
        if v["settled"] is not None:
            verdict += (", settled" if v["settled"] else ", not settled") + \
                f" by its pairs (confidence {v['confidence']:.3g})"
        lines.append(f"{name}: {v['measured']:.4g} ({v['target']}): {verdict}")
    return lines


def _settled(holds, kind, bound, figures):
    if holds is None or not figures:
        return {"median_intervals": None, "confidence": None, "settled": None}
    return {"median_intervals": [f["median_interval"] for f in figures],
            "confidence": min(f["median_interval_confidence"] for f in figures),
            "settled": settled(holds, kind, bound, figures)}


def require_arguments(repetitions, campaign_runs, campaign_pairs, name=str):
    """benchmark's counts, each refused in one line before any work starts that names it
    as `name(keyword)` (scripts/bench_simulation.py passes its flags' spelling)."""
    if repetitions < 1:
        raise ValueError(f"{name('repetitions')}: {repetitions} is invalid; give at least 1")
    if campaign_runs == 1 or campaign_runs < 0:
        raise ValueError(f"{name('campaign_runs')}: {campaign_runs} is invalid; give 0 or "
                         "at least 2")
    if campaign_runs:
        require_pairs(name("campaign_pairs"), campaign_pairs)


def benchmark(ideal, twin, repetitions=5, step_samples=2000, startup=True, contact=True,
              campaign_runs=16, beside=None, campaign_pairs=4):
    """Every figure of scripts/bench_simulation.py as one dictionary (see README,
    "Performance"): interleaved loop timings and their ratios, the controller step, the
    build and start-up times, the Nash solve against Drake's LQR (also under load), the
    contact main job, a campaign's overhead and parallel efficiency, and the targets.
    beside: a second ideal scenario, its run against its C++ loop (the run's ratio
    beside the point of the target). campaign_pairs: the campaign's pairs at each run length
    (campaign_bench.bench_campaign)."""
    require_arguments(repetitions, campaign_runs, campaign_pairs)
    timings, loops, walls = loop_timings(ideal, twin, repetitions, beside)
    ratio = lambda a, b: timings[b]["min_s"] / timings[a]["min_s"]
    ratios = {"ideal_run": ratio("ideal_nash_run", "ideal_cpp_logged"),
              "ideal_logged": ratio("ideal_nash_logged", "ideal_cpp_logged"),
              "ideal_unlogged": ratio("ideal_nash_unlogged", "ideal_cpp_unlogged"),
              "twin_logged": ratio("twin_nash_logged", "twin_cpp_logged")}
    runs = {"ideal_run": ("ideal_nash_run", "ideal_cpp_logged")}
    if beside is not None:
        ratios["beside_run"] = ratio("beside_nash_run", "beside_cpp_logged")
        runs["beside_run"] = ("beside_nash_run", "beside_cpp_logged")
    paired = {k: paired_ratio(walls, *loops_of) for k, loops_of in runs.items()}
    pairs = {k: paired_figures(paired_ratios(walls, *loops_of)) if repetitions >= 2 else None
             for k, loops_of in runs.items()}
    result = {
        "timings": timings,
        "rtf_ratio_nash_over_cpp": ratios,
        "rtf_ratio_nash_over_cpp_paired": paired,
        "rtf_ratio_nash_over_cpp_pairs": pairs,
        "twin_real_time_factor": twin.duration / timings["twin_nash_logged"]["min_s"],
        "twin_real_time_factor_as_run": twin.duration / timings["twin_nash_run"]["min_s"],
        "controller_step_us": {"nash": controller_step_us(loops["ideal_nash_unlogged"],
                                                          step_samples),
                               "cpp": controller_step_us(loops["ideal_cpp_unlogged"],
                                                         step_samples)},
        "build_s": {"ideal": build_time_s(ideal), "twin": build_time_s(twin)},
        "startup_s": startup_time_s() if startup else None,
        "nash_solve": nash_solve(),
        "contact_main_job": paired_main_job() if contact else None,
        "campaign": None,
    }
    if campaign_runs:
        result["campaign"] = campaign_beside(campaign_runs, pairs=campaign_pairs)
    result["threads"] = _thread_pools()
    result["malloc"] = malloc_in_use()
    result["targets"] = verdicts(headline_figures(result), headline_pairs(result))
    result["targets_unpaired"] = unpaired_figures(result)
    result["campaign_beside_dask_reference"] = beside_dask_reference(result["campaign"])
    return result


CAMPAIGN_RUN_LENGTHS_S = (2.0, 4.0, 8.0)   # simulated s a run: the point and either side


def campaign_beside(runs, lengths=CAMPAIGN_RUN_LENGTHS_S, pairs=4):
    """The campaign benchmark (campaign_bench.bench_campaign) at each run length, so that
    a target is held across run lengths and not at one: the headline figures are the
    worst over them."""
    from baxter_nash.diagrams.studies.campaign_bench import bench_campaign
    return {"by_run_length": {f"{d:g} s": bench_campaign(runs, d, pairs=pairs)
                              for d in lengths}}


def headline_figures(result):
    """The figures the targets bound, from a benchmark's result: each the worse of the
    scenario and beside it (run lengths for a campaign), each measured with the
    machine's drift taken out (`paired_ratio`, campaign_bench.drift_free)."""
    solve, contact, campaign = result["nash_solve"], result["contact_main_job"], \
        result["campaign"]
    return {
        "run_over_simplest_cpp": min(result["rtf_ratio_nash_over_cpp_paired"].values()),
        "nash_solve_over_lqr": solve["ratio"],
        "nash_solve_max_ms_two_busy_processes":
            solve["under_two_busy_processes"]["as_solved"]["max_ms"],
        "contact_main_job_real_time_factor": contact and contact["real_time_factor"],
        **_campaign_worst(campaign, "overhead_fraction_of_bare_run_paired",
                          "parallel_efficiency_paired"),
    }


def headline_pairs(result):
    """{target: the paired figures (pairs.paired_figures) whose medians its headline figure
    takes the worst of}, for the targets measured in pairs: the run's rounds against C++
    (each scenario), and the campaign's pairs (each run length)."""
    runs = [f for f in (result.get("rtf_ratio_nash_over_cpp_pairs") or {}).values() if f]
    out = {"run_over_simplest_cpp": runs}
    if result["campaign"]:
        by_length = result["campaign"]["by_run_length"].values()
        out["campaign_overhead_fraction_of_bare_run"] = [c["paired_overhead"]
                                                         for c in by_length]
        out["campaign_parallel_efficiency_two_workers"] = [c["paired_parallel_efficiency"]
                                                           for c in by_length]
    return out


def _campaign_worst(campaign, overhead, efficiency):
    """The largest overhead and smallest efficiency over a campaign's run lengths (None
    without a campaign)."""
    if not campaign:
        return {"campaign_overhead_fraction_of_bare_run": None,
                "campaign_parallel_efficiency_two_workers": None}
    by_length = campaign["by_run_length"].values()
    return {"campaign_overhead_fraction_of_bare_run": max(c[overhead] for c in by_length),
            "campaign_parallel_efficiency_two_workers": min(c[efficiency] for c in by_length)}


def beside_dask_reference(campaign):
    """By run length, the campaign's paired overhead and efficiency beside Dask's own figures
    for a reference task of the same length (campaign_bench.drift_free): {} where the
    reference was not measured."""
    return {length: {k: c[k] for k in BESIDE_DASK_REFERENCE}
            for length, c in ((campaign or {}).get("by_run_length") or {}).items()
            if "dask_reference" in c}


BESIDE_DASK_REFERENCE = ("overhead_fraction_of_bare_run_paired",
                         "overhead_fraction_of_bare_run_dask_reference",
                         "parallel_efficiency_paired", "parallel_efficiency_dask_reference")


def unpaired_figures(result):
    """The same figures as the minimums and brackets measure them (min of the run's
    times over min of C++'s; campaigns against bare runs just before and after), which
    the machine's drift enters: for the record beside the targets."""
    ratios = result["rtf_ratio_nash_over_cpp"]
    return {"run_over_simplest_cpp": min(ratios[k] for k in ("ideal_run", "beside_run")
                                         if k in ratios),
            **_campaign_worst(result["campaign"], "overhead_fraction_of_bare_run",
                              "parallel_efficiency")}


def _thread_pools():
    """The thread pools this process loaded (threadpoolctl), for the record."""
    from threadpoolctl import threadpool_info
    return [{k: p.get(k) for k in ("internal_api", "num_threads", "version")}
            for p in threadpool_info()]


def _busy_processes(count):
    """`count` Python processes spinning on the cores (the load of the solve test)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]


def solve_under_load(game, solves=50, busy=2):
    """Wall times (ms) of `solves` Nash solves while `busy` processes keep the cores
    busy: as `solve_nash_care` solves the game (the paper game splits per joint) and by
    the whole game's Newton method, which runs on one BLAS thread."""
    from baxter_nash.analysis import solve_nash_care
    times = {"as_solved": [], "whole_game_newton": []}
    spinners = _busy_processes(busy)
    try:
        time.sleep(0.5)
        for _ in range(solves):
            for name, method in (("as_solved", "auto"), ("whole_game_newton", "newton")):
                start = time.perf_counter()
                solve_nash_care(game, method=method)
                times[name].append(1e3 * (time.perf_counter() - start))
    finally:
        for p in spinners:
            p.kill()
            p.wait()
    return {name: dict(max_ms=max(t), median_ms=statistics.median(t), solves=solves)
            for name, t in times.items()}


def nash_solve(repeats=40):
    """The paper game's Nash solve against Drake's LQR on the same 14 states (median
    ms, interleaved) and under load (`solve_under_load`). The game splits per joint
    (analysis.subgames); the whole game's Newton solve, the path of a game that does
    not split, is timed beside it."""
    from baxter_nash.analysis import bench, games, solve_nash_care
    game = games.paper_game(quiet=True)
    nash_ms, whole_ms, lqr_ms = (1e3 * t for t in bench.interleaved_medians(
        [lambda: solve_nash_care(game), lambda: solve_nash_care(game, method="newton"),
         bench.lqr_reference(game)], repeats))
    solution = solve_nash_care(game)
    return {"nash_median_ms": nash_ms, "lqr_median_ms": lqr_ms, "ratio": nash_ms / lqr_ms,
            "iterations": solution.iterations, "path": solution.attempts[-1],
            "whole_game_newton": {"median_ms": whole_ms, "ratio": whole_ms / lqr_ms},
            "under_two_busy_processes": solve_under_load(game)}
