"""The contact world: a gripper on the arm, a free block, and the grasp sequence.

A discrete MultibodyPlant (SAP) holds the true arm with the gripper of
models.generate, the table, obstacle and place marker welded, and the block free with
its mass and friction. The fingers are driven by a PD loop of Drake's primitives towards a
scheduled opening, through a Saturation at the grasp force (a force-limited close),
on the plan's timing: open until the arm reaches the block, closing at the fingers'
speed and squeezing through the lift and carry, released and opening at the place.
After the lift the controller may know the block (`Grasp.payload_known`,
systems.KnownPayload adds its weight), or not (the arm sags).
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import OutputPort
from pydrake.systems.primitives import Adder, MatrixGain, Multiplexer, Saturation, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from baxter_nash import models
from baxter_nash.models import generate as scene
from baxter_nash.systems import ContactMonitor, KnownPayload

from baxter_nash.diagrams.arm import TRUE_ARM_STREAM, add_arm
from baxter_nash.diagrams.config.validators import check_bool, check_number
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.world.parts import WorldParts
from baxter_nash.diagrams.world.welded import Welded

FINGER_KP, FINGER_KD = 2000.0, 4.0     # N/m, N s/m: the fingers' position loop
OPEN = 0.04                            # m, each finger's half-opening when open
FINGER_SPEED_MAX = 1.0                 # m/s: faster, a 1 ms step meets the block 1 mm deep


@dataclass
class Grasp:
    """The contact world's grasp (`world: !Contact {grasp: ...}`).

    finger_force_n: each finger's force limit when closing on the block (N);
    finger_speed_m_s: each finger's speed closing and opening (m/s; Baxter's is not
      published): a discrete step of h meets the block up to speed * h deep;
    payload_known: after the lift the controller's model includes the block's weight;
    dwell_s: the arm rests this long at the block and at the place (the fingers move);
    hold_after_lift_s: an extra rest in the air after the lift (to measure the sag);
    drop_distance_m: the block farther than this from the grasp point while carried
    counts as dropped.
    """

    finger_force_n: float = 15.0
    finger_speed_m_s: float = 0.1
    payload_known: bool = True
    dwell_s: float = 1.0
    hold_after_lift_s: float = 0.0
    drop_distance_m: float = 0.02
    place_tolerance_m: float = 0.01

    def validate(self, prefix="grasp", force_limit=models.GRIPPER.force_limit):
        check_number(f"{prefix}.finger_force_n", self.finger_force_n, 0.0, force_limit)
        check_number(f"{prefix}.finger_speed_m_s", self.finger_speed_m_s, 0.0,
                     FINGER_SPEED_MAX)
        check_bool(f"{prefix}.payload_known", self.payload_known)
        check_number(f"{prefix}.dwell_s", self.dwell_s, 0.2, 10.0, low_open=False)
        check_number(f"{prefix}.hold_after_lift_s", self.hold_after_lift_s, 0.0, 30.0,
                     low_open=False)
        check_number(f"{prefix}.drop_distance_m", self.drop_distance_m, 0.0, 1.0)
        check_number(f"{prefix}.place_tolerance_m", self.place_tolerance_m, 0.0, 1.0)
        close = self.closing_s()
        if close > self.dwell_s:
            raise ConfigError(
                f"{prefix}.dwell_s: {self.dwell_s:g} is shorter than the fingers' close "
                f"({close:.3g} s at finger_speed_m_s {self.finger_speed_m_s:g}); give "
                f"dwell_s at least {math.ceil(close * 100) / 100:g} or a faster finger speed")
        return self

    def squeeze_opening(self):
        """Each finger's target while it holds: inside the block's face by twice the
        force limit's worth of the position loop, so that the limit sets the squeeze."""
        return carry_opening() - 2.0 * self.finger_force_n / FINGER_KP

    def closing_s(self):
        """From the arrival at the block to the full squeeze, at the fingers' speed."""
        return (OPEN - self.squeeze_opening()) / self.finger_speed_m_s


def carry_opening():
    """Each finger's half-opening on the block (the controller's lumped gripper)."""
    return scene.BLOCK_SIZE / 2


def _filter_self_collisions(plant, scene_graph, instances):
    bodies = [plant.get_body(b) for i in instances for b in plant.GetBodyIndices(i)]
    group = plant.CollectRegisteredGeometries(bodies)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(group))


def add_contact_world(builder, scenario):
    """The true arm with its gripper, and the contact scene with the free block."""
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("baxter")
    true_arm = dataclasses.replace(scenario.plant, with_gripper=False)   # the real one below
    arm = add_arm(plant, true_arm, scenario.seed, TRUE_ARM_STREAM,
                  description=scenario.arm_description, pictures=True)
    gripper = models.add_gripper(plant, arm, scenario.arm_description)
    scn = models.add_contact_scene(plant)
    plant.Finalize()
    _filter_self_collisions(plant, scene_graph, [arm, gripper])
    return WorldParts(plant, scene_graph, arm, scn, gripper,
                      description=scenario.arm_description)


def finger_schedule(plan, grasp):
    """Each finger's half-opening target s(t) (its rate, the velocity target): open until
    the arm arrives at the block, then closing at the finger speed to the squeeze (the
    force limit sets the grip), held through the lift and carry; at the place the
    squeeze released at once (the target steps to the block's face) and the fingers
    opening at the finger speed."""
    hold, face, speed = grasp.squeeze_opening(), carry_opening(), grasp.finger_speed_m_s
    closed = plan.grasp_time + grasp.closing_s()
    opened = plan.release_time + (OPEN - face) / speed
    s = PiecewisePolynomial.FirstOrderHold(
        [0.0, plan.grasp_time, closed, plan.release_time],
        np.full((2, 4), [OPEN, OPEN, hold, hold]))
    s.ConcatenateInTime(PiecewisePolynomial.FirstOrderHold(
        [plan.release_time, opened, opened + 1.0], np.full((2, 3), [face, OPEN, OPEN])))
    return s


def add_gripper_driver(builder, world, plan, grasp):
    """A PD loop on the fingers from Drake's primitives, its force clipped at the grasp
    force: f = kp (s_des - s) + kd (sdot_des - sdot). (Drake's PidController would add
    an integrator state, and with it a continuous state that makes the whole discrete
    loop integrate between its steps.)"""
    plant = world.plant
    n = plant.num_velocities(world.gripper)
    force = grasp.finger_force_n
    target = builder.AddNamedSystem("finger_targets",
                                    TrajectorySource(finger_schedule(plan, grasp), 1))
    states = builder.AddNamedSystem("finger_states", Multiplexer([2 * n, 2 * n]))
    gains = np.hstack([FINGER_KP * np.eye(n), FINGER_KD * np.eye(n)])
    pd = builder.AddNamedSystem("finger_controller", MatrixGain(np.hstack([gains, -gains])))
    clip = builder.AddNamedSystem("finger_force_limit", Saturation(np.full(n, -force),
                                                                   np.full(n, force)))
    builder.Connect(target.get_output_port(), states.get_input_port(0))
    builder.Connect(plant.get_state_output_port(world.gripper), states.get_input_port(1))
    builder.Connect(states.get_output_port(), pd.get_input_port())
    builder.Connect(pd.get_output_port(), clip.get_input_port())
    builder.Connect(clip.get_output_port(), plant.get_actuation_input_port(world.gripper))
    return clip.get_output_port()


def add_known_payload(builder, command, state, model, plan, frame):
    """command + the block's weight on the controller's model, from the lift to the
    place (the controller knows the block once it has it). `model` must outlive the
    diagram: the loop's controller models are owned by it."""
    payload = builder.AddNamedSystem("known_payload", KnownPayload(
        model, frame, [0.0, 0.0, plan.tcp_offset], scene.BLOCK_MASS,
        plan.grasp_end, plan.release_time))
    builder.Connect(state, payload.state)
    return add_payload_to_command(builder, command, payload.generalized_force)


def add_payload_to_command(builder, command, payload):
    """command + payload (ports of generalized forces), as `command_with_payload`."""
    total = builder.AddNamedSystem("command_with_payload", Adder(2, command.size()))
    builder.Connect(command, total.get_input_port(0))
    builder.Connect(payload, total.get_input_port(1))
    return total.get_output_port()


def add_contact_monitor(builder, world, period):
    plant = world.plant
    fingers = [plant.GetBodyByName(f"{side}_finger", world.gripper).index()
               for side in ("left", "right")]
    monitor = builder.AddNamedSystem("contact_monitor", ContactMonitor(
        fingers, plant.GetBodyByName("block", world.scene).index(),
        plant.GetBodyByName("obstacle", world.scene).index(), period))
    builder.Connect(plant.get_contact_results_output_port(), monitor.contact_results)
    return monitor.record


def contact_log_ports(world, record: OutputPort = None):
    """The ports the contact world logs: the block's and the fingers' states, and the
    contact monitor's `record` where there is one."""
    plant = world.plant
    ports = {"block_state": plant.get_state_output_port(world.scene),
             "gripper_state": plant.get_state_output_port(world.gripper)}
    if record is not None:
        ports["contact_record"] = record
    return ports


def distance_to_marker(position):
    """The horizontal distance (m) from the place marker of a world `position` [x, y, z]."""
    return float(np.linalg.norm(np.asarray(position)[:2] - np.array(scene.PLACE_XY)))


def _poses(plant, arm, frame_name, block_positions, arm_positions, tcp_offset):
    """World poses of the grasp point and of the block at each logged sample."""
    ctx = plant.CreateDefaultContext()
    frame = plant.GetFrameByName(frame_name, arm)
    tcp = RigidTransform([0.0, 0.0, tcp_offset])
    X_WT, X_WB = [], []
    for q, b in zip(arm_positions, block_positions):
        plant.SetPositions(ctx, arm, q)
        X_WT.append(plant.CalcRelativeTransform(ctx, plant.world_frame(), frame) @ tcp)
        quat = Quaternion(b[:4] / np.linalg.norm(b[:4]))
        X_WB.append(RigidTransform(quat, b[4:7]))
    return X_WT, X_WB


def _angle(R):
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R.matrix()) - 1.0) / 2.0))))


def _carried(t, X_WT, X_WB, plan, drop_distance):
    """Whether the block was in the hand at the lift, how it moved in the hand while
    carried, and when and where it was lost if it was. In the hand: at the grasp point
    (within `drop_distance`) at the lift, or held elsewhere between the fingers and
    lifted with them (a block half its size higher without leaving its place in the
    hand); lost: moved in the hand by more than `drop_distance` from where it was held."""
    window = np.nonzero((t >= plan.grasp_end) & (t <= plan.release_time))[0]
    none = dict(carried_translation_m=None, carried_rotation_deg=None, block_dropped=False,
                dropped_at_s=None, dropped_at_m=None)
    if not window.size:
        return dict(grasped=False, **none)
    rel = [X_WT[k].inverse() @ X_WB[k] for k in window]
    first = rel[0]
    moved = [float(np.linalg.norm(r.translation() - first.translation())) for r in rel]
    dropped = next((j for j, m in enumerate(moved) if m > drop_distance), len(moved))
    rise = [X_WB[k].translation()[2] - X_WB[window[0]].translation()[2] for k in window]
    lifted_in_hand = max(rise[:dropped], default=0.0) > scene.BLOCK_SIZE / 2
    if np.linalg.norm(first.translation()) > drop_distance and not lifted_in_hand:
        return dict(grasped=False, **none)       # the fingers closed beside the block
    turned = [_angle(first.rotation().inverse() @ r.rotation()) for r in rel]
    k = None if dropped == len(moved) else window[dropped]
    return dict(grasped=True, carried_translation_m=max(moved), carried_rotation_deg=max(turned),
                block_dropped=k is not None, dropped_at_s=None if k is None else float(t[k]),
                dropped_at_m=None if k is None else X_WB[k].translation().tolist())


def contact_metrics(result):
    """The block's fate (README, "metrics.json" contact keys)."""
    loop, s = result.loop, result.series
    plan = loop.plan
    X_WT, X_WB = _poses(loop.plant, loop.arm, loop.world_parts.description.gripper_frame,
                        s["block_state"][:, :7], result.q, plan.tcp_offset)
    final = X_WB[-1]
    record = s["contact_record"][-1]
    lifted = bool(np.max(s["block_state"][:, 6]) > scene.TABLE_TOP_Z + scene.BLOCK_SIZE)
    return dict(
        final_position_m=final.translation().tolist(),
        distance_to_marker_m=distance_to_marker(final.translation()),
        tilt_deg=math.degrees(math.acos(max(-1.0, min(1.0, final.rotation().matrix()[2, 2])))),
        lifted=lifted,
        touched_obstacle=bool(record[1] >= 0.0),
        obstacle_contact_s=None if record[1] < 0.0 else float(record[1]),
        max_finger_penetration_m=float(record[0]),
        max_penetration_m=float(record[2]),
        **_carried(result.t, X_WT, X_WB, plan, loop.scenario.world.grasp.drop_distance_m))


def task_failures(block, grasp, plan, run_end):
    """[(time, why)] of each way the pick-and-place failed, earliest first ([]: done)."""
    found = []
    if run_end < plan.release_end:
        found.append((run_end, f"the run ended at {run_end:g} s, before the arm left the "
                               f"place at {plan.release_end:g} s (raise duration)"))
    if not block["grasped"] and run_end >= plan.grasp_end:
        found.append((plan.grasp_end, "the fingers closed beside the block (not grasped)"))
    if block["block_dropped"]:
        found.append((block["dropped_at_s"], f"the block was dropped at "
                                             f"{block['dropped_at_s']:.3f} s"))
    if block["touched_obstacle"]:
        found.append((block["obstacle_contact_s"], "the obstacle was touched at "
                                                   f"{block['obstacle_contact_s']:.3f} s"))
    if block["distance_to_marker_m"] > grasp.place_tolerance_m and run_end >= plan.release_end:
        found.append((run_end, f"the block ended {1e3 * block['distance_to_marker_m']:.1f} mm "
                               f"from the marker (tolerance {1e3 * grasp.place_tolerance_m:g} mm)"))
    return sorted(found, key=lambda f: f[0])


def task_summary(block):
    """The task's outcome in one line."""
    grip = "grasped" if block["grasped"] else "not grasped"
    drop = f"dropped at {block['dropped_at_s']:.3f} s" if block["block_dropped"] else "not dropped"
    obstacle = (f"obstacle touched at {block['obstacle_contact_s']:.3f} s"
                if block["touched_obstacle"] else "obstacle untouched")
    return (f"block {grip}, {drop}, {obstacle}, ends {1e3 * block['distance_to_marker_m']:.1f} "
            "mm from the marker")


@dataclass
class Contact:
    """`world: !Contact {grasp: ...}`: the gripper on the arm, the free block and the grasp
    on a discrete plant (SAP); the task's verdict is in the metrics' `block`."""

    grasp: Grasp = dataclasses.field(default_factory=Grasp)

    def validate(self, scenario):
        arm = scenario.arm_description
        if not arm.contact_gripper:
            raise ConfigError(f"world: !Contact is invalid on the arm {arm.name}: the contact "
                              "world's parallel gripper is Baxter's; use world: !Welded {}")
        self.grasp.validate("world.grasp", models.gripper_of(arm).force_limit)
        if not scenario.plant_config.time_step:
            raise ConfigError("plant_config.time_step: 0.0 is invalid for world: !Contact; "
                              "the contact world is a discrete plant (SAP), e.g. 0.001")
        return self

    @property
    def gripper_opening(self):
        """The controller's model carries the gripper as one body, fingers on the block."""
        return carry_opening()

    def plan_inputs(self, trajectory_duration, arm):
        """The arguments of loop.task.plan_pick_and_place: the grasp point beyond the
        gripper frame, and the dwells for the fingers."""
        g = self.grasp
        return (float(trajectory_duration), models.gripper_of(arm).tcp_offset,
                float(g.dwell_s),
                float(g.hold_after_lift_s))

    def add_to(self, builder, scenario):
        return add_contact_world(builder, scenario)

    needs_gripper = True          # the arm the scenario describes carries a gripper here

    def command_with_task(self, builder, command, state, model, plan, arm):
        """The command plus the block's weight once carried, when the controller knows it."""
        if not self.grasp.payload_known or plan is None:
            return command
        return add_known_payload(builder, command, state, model, plan, arm.gripper_frame)

    def add_task(self, builder, parts, plan, grasp_period):
        """The fingers' driver and the contact monitor; the ports they log."""
        if plan is None:
            return {}
        add_gripper_driver(builder, parts, plan, self.grasp)
        return contact_log_ports(parts, add_contact_monitor(builder, parts, grasp_period))

    def set_initial_state(self, parts, plant_context):
        parts.plant.SetPositions(plant_context, parts.gripper, [OPEN, OPEN])

    def metrics(self, result):
        return {"block": contact_metrics(result)} if "block_state" in result.series else {}

    def task_status(self, metrics, result):
        """("task_failed", time, detail) of a pick-and-place not done, or None."""
        block = metrics.get("block")
        if block is None or result.loop.plan is None:
            return None
        run_end = float(result.t[-1]) if len(result.t) else 0.0
        failures = task_failures(block, self.grasp, result.loop.plan, run_end)
        if not failures:
            return None
        return "task_failed", float(failures[0][0]), "; ".join(why for _, why in failures)

    def rigid_counterpart(self, scenario):
        """The welded world whose arm carries the gripper as one rigid body (fingers on
        the block, as the controller's model has it), the plant and hardware kept: the
        twin's loop without the free block, whose quaternion Drake cannot linearise about
        an unset state."""
        return dataclasses.replace(
            scenario, world=Welded(), plant=dataclasses.replace(scenario.plant, with_gripper=True),
            controller_model=dataclasses.replace(scenario.controller_model, with_gripper=True))

    def welded_counterpart(self, scenario):
        """`rigid_counterpart`, continuous, without hardware."""
        rigid = self.rigid_counterpart(scenario)
        return rigid.world.welded_counterpart(rigid)

    def ideal_plant_config(self, scenario):
        """The contact world keeps its discrete plant, which its contact needs."""
        return scenario.plant_config

    def description(self):
        return ("The world has contact: a parallel gripper (masses and forces assumed, "
                "models/generate.py) grasps the free block, on a discrete plant (Drake's "
                "SAP solver, 1 ms); the controller's model carries the gripper as one "
                "rigid body" + (" and, once lifted, the block's weight."
                                if self.grasp.payload_known else ", and does not know the block."))
