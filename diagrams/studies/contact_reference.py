"""The contact main job beside its all-C++ reference, in pairs.

The reference is the main job's own loop (the same plant, contact, SAP settings,
controller, gripper driver, loggers and limits check) with its two Python systems
replaced by Drake's C++ ones:
- the known payload (systems.KnownPayload, J_P(q)' m g from the lift to the place) by
  its torque replayed from a main job's log, a first-order hold in a `TrajectorySource`,
  stepping on and off at the same instants;
- the contact monitor (systems.ContactMonitor) left out, and its record's logger: the
  reference has no verdict on the obstacle or the fingers, only the block's and the
  fingers' paths, logged as the main job logs them.

So the reference's real-time factor is what this physics costs on this machine in the
same minutes, with no Python at a step. The main job over it, pair by pair, is the
share the Python systems leave; where the reference itself runs below the main job's
target, no work on the project's Python can meet the target in those minutes.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
from baxter_nash.diagrams.run.simulate import run_loop, simulate
from baxter_nash.diagrams.scenario import load_scenario
from baxter_nash.diagrams.studies.pairs import in_turn, paired_figures, require_pairs
from baxter_nash.diagrams.world.contact import (Contact, add_gripper_driver,
                                                add_payload_to_command, contact_log_ports,
                                                distance_to_marker)

STEP_S = 1e-6      # the payload's replay steps on and off within this


def _states_at(result, times):
    """The logged arm state [q; v] at each of `times`, linearly interpolated (a row each)."""
    x = np.hstack([result.q, result.v])
    return np.column_stack([np.interp(times, result.t, column) for column in x.T])


def replayed_payload(result):
    """The known payload's torque over a main job's run, as a first-order hold through
    the logged states (and through each end of its window, where it steps): the
    KnownPayload system of that run evaluated at each time."""
    payload = result.loop.diagram.GetSubsystemByName("known_payload")
    context = payload.CreateDefaultContext()
    t = result.t
    ends = [payload.start - STEP_S, payload.start, payload.end - STEP_S, payload.end]
    times = np.unique(np.clip(np.concatenate([t, ends]), t[0], t[-1]))
    values = []
    for time, state in zip(times, _states_at(result, times)):
        context.SetTime(time)
        payload.state.FixValue(context, state)
        values.append(payload.generalized_force.Eval(context))
    return PiecewisePolynomial.FirstOrderHold(times, np.array(values).T)


@dataclass
class ReplayedContact(Contact):
    """The contact world with the known payload replayed and no contact monitor (module
    docstring); only for the benchmark's reference."""

    payload: PiecewisePolynomial = None

    def command_with_task(self, builder, command, state, model, plan, arm):
        source = builder.AddNamedSystem("replayed_payload", TrajectorySource(self.payload))
        return add_payload_to_command(builder, command, source.get_output_port())

    def add_task(self, builder, parts, plan, grasp_period):
        add_gripper_driver(builder, parts, plan, self.grasp)
        return contact_log_ports(parts)


def check_main_job(scenario, config):
    """Refuse, in one line naming the scenario file, a scenario with nothing to replay: not
    the contact world, or a payload the controller does not know."""
    if not isinstance(scenario.world, Contact):
        raise ValueError(f"config: {config} has world !{type(scenario.world).__name__}; the "
                         "contact reference needs a scenario with world: !Contact")
    if not scenario.world.grasp.payload_known:
        raise ValueError(f"config: {config} has world.grasp.payload_known false; the "
                         "contact reference replays the known payload, so give it true")


def reference_loop(main):
    """The reference's closed loop for a main job's result `main` (its plan reused)."""
    scenario = main.scenario
    world = ReplayedContact(grasp=scenario.world.grasp, payload=replayed_payload(main))
    return build_closed_loop(dataclasses.replace(scenario, world=world), plan=main.loop.plan)


def block_position(result):
    """The block's final position (m) in the world."""
    return result.series["block_state"][-1][4:7]


def paired_main_job(config="scenarios/pick_and_place.yaml", pairs=2):
    """The main job simulated as `run` does and its reference (module docstring), in
    `pairs` pairs, the order swapped from pair to pair (the first pair's main job first:
    it gives the payload's replay): `main_job_figures`, the `reference_figures`, and the
    main job's real-time factor over the reference's, pair by pair
    (`pairs.paired_figures`)."""
    require_pairs("pairs", pairs)
    scenario = load_scenario(config)
    check_main_job(scenario, config)
    mains, references = [], []

    def main():
        mains.append(simulate(scenario))
        return mains[-1].wall_time_s

    def reference():
        references.append(run_loop(reference_loop(mains[0])))
        return references[-1].wall_time_s
    walls = [in_turn(k, main, reference) for k in range(pairs)]
    best = min(mains, key=lambda r: r.wall_time_s)
    return {**main_job_figures(config, mains, best),
            "reference": reference_figures(references, best),
            "main_job_over_reference_paired": paired_figures([r / m for m, r in walls])}


def main_job_figures(config, mains, best):
    """The main job's wall time and real-time factor (its best run `best` of `mains`) and
    the task's outcome."""
    block = best.metrics["block"]
    return {"config": config, "wall_s": best.wall_time_s,
            "real_time_factor": best.scenario.duration / best.wall_time_s,
            "walls_s": [r.wall_time_s for r in mains],
            "status": best.metrics["status"]["status"],
            "outcome": {k: block[k] for k in ("grasped", "distance_to_marker_m",
                                              "touched_obstacle", "max_finger_penetration_m",
                                              "max_penetration_m")},
            "final_error_max_rad": best.metrics["final_error_max_rad"]}


def reference_figures(references, best):
    """The reference's real-time factor (its fastest run), and where its block ends: from
    the marker, and from the block of the main job's best run `best`."""
    fastest = min(references, key=lambda r: r.wall_time_s)
    end = block_position(fastest)
    return {"real_time_factor": fastest.scenario.duration / fastest.wall_time_s,
            "walls_s": [r.wall_time_s for r in references],
            "status": fastest.status.status,
            "distance_to_marker_m": distance_to_marker(end),
            "final_block_from_main_job_m": float(np.linalg.norm(end - block_position(best)))}


def reference_line(contact):
    """One line: the main job's real-time factor beside its reference's (`paired_main_job`)."""
    ref, paired = contact["reference"], contact["main_job_over_reference_paired"]
    return (f"contact main job beside its all-C++ reference: real-time factor "
            f"{contact['real_time_factor']:.3g} against {ref['real_time_factor']:.3g}, "
            f"{paired['median']:.3g} of it (median of {paired['pairs']} pairs); the "
            f"reference's block ends {1e3 * ref['final_block_from_main_job_m']:.2g} mm from "
            f"the main job's")
