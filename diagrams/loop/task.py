"""The pick-and-place task: gripper targets -> IK joint waypoints -> a C2 joint trajectory.

Targets (the grasp point, world frame): above the block, at the block, lift, over the
obstacle, above the place marker, place, retreat; the gripper's z axis points down.
Each is solved by Drake's InverseKinematics from the previous posture (joint limits
with a margin, least joint motion). The trajectory is then checked by forward
kinematics: every target within 1 cm, and the arm and the carried block at least
5 cm from the obstacle at every sampled instant.

The grasp point is the gripper frame itself on the welded world's bare arm, and
`tcp_offset` beyond it along the gripper's z with the contact world's gripper; there
the arm also dwells at the block and at the place (`dwell`: the fingers close and open)
and may hold after lifting (`hold`). A plan depends only on these inputs and the model
files, and is cached by them on disk (`plan_cache_dir`), so repeated runs skip the IK.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve
from pydrake.systems.framework import DiagramBuilder

from baxter_nash import models
from baxter_nash.models import generate as scene
from baxter_nash.systems import SmoothJointTrajectory

BLOCK_HALF = scene.BLOCK_SIZE / 2
BLOCK_Z = scene.TABLE_TOP_Z + BLOCK_HALF
OBSTACLE_TOP = scene.TABLE_TOP_Z + scene.OBSTACLE_SIZE[2]
TRAVEL_Z = OBSTACLE_TOP + 0.16
TARGETS = (
    ("above block", (scene.BLOCK_XY[0], scene.BLOCK_XY[1], BLOCK_Z + 0.12)),
    ("at block", (scene.BLOCK_XY[0], scene.BLOCK_XY[1], BLOCK_Z)),
    ("lift", (scene.BLOCK_XY[0], scene.BLOCK_XY[1], TRAVEL_Z)),
    ("over obstacle", (scene.OBSTACLE_XY[0], scene.OBSTACLE_XY[1], TRAVEL_Z)),
    ("above place", (scene.PLACE_XY[0], scene.PLACE_XY[1], TRAVEL_Z)),
    ("place", (scene.PLACE_XY[0], scene.PLACE_XY[1], BLOCK_Z)),
    ("retreat", (scene.PLACE_XY[0], scene.PLACE_XY[1], BLOCK_Z + 0.15)),
)
LIMIT_MARGIN = 0.1             # rad kept from every joint limit
TARGET_TOL = 2e-4              # m, IK position tolerance (the check asks for 1 cm)
DOWN_TOL = 0.02                # rad between the gripper z axis and the world -z
PLAN_VERSION = 2               # bump when the planning itself changes


class PlanningError(RuntimeError):
    pass


@dataclass
class Plan:
    trajectory: SmoothJointTrajectory
    names: tuple                   # the waypoints' names ("home", targets, dwells)
    targets: np.ndarray            # (n_targets, 3) grasp-point targets
    grasp_time: float              # the arm arrives at the block
    grasp_end: float               # and leaves it (after the dwell)
    release_time: float            # arrives at the place
    release_end: float             # and leaves it
    tcp_offset: float              # m, the grasp point beyond the gripper frame along z
    target_errors: np.ndarray      # m, FK distance from each target at its waypoint time
    obstacle_clearance: float      # m, smallest arm-obstacle distance along the trajectory
    block_clearance: float         # m, smallest carried-block-obstacle distance (lower bound)
    peak_speed_ratio: float        # max |v_k| / v_limit_k along the trajectory


def _scene_plant(description):
    builder = DiagramBuilder()
    plant, scene_graph, arm, scn = models.add_arm_and_scene(builder, arm=description)
    diagram = builder.Build()
    return diagram, plant, scene_graph, arm, scn


def _solve_ik(plant, context, target, q_prev, lower, upper, tcp_offset, gripper):
    """The posture putting the grasp point at the target, the gripper pointing down and,
    with a gripper (tcp_offset > 0), its fingers closing along the world's y axis,
    square to the axis-aligned block's faces."""
    ik = InverseKinematics(plant, context, with_joint_limits=False)
    q = ik.q()
    p = np.asarray(target)
    ik.AddPositionConstraint(gripper, np.array([0.0, 0.0, tcp_offset]), plant.world_frame(),
                             p - TARGET_TOL, p + TARGET_TOL)
    ik.AddAngleBetweenVectorsConstraint(plant.world_frame(), np.array([0.0, 0.0, -1.0]),
                                        gripper, np.array([0.0, 0.0, 1.0]), 0.0, DOWN_TOL)
    if tcp_offset:
        ik.AddAngleBetweenVectorsConstraint(plant.world_frame(), np.array([1.0, 0.0, 0.0]),
                                            gripper, np.array([0.0, 1.0, 0.0]),
                                            np.pi / 2 - DOWN_TOL, np.pi / 2 + DOWN_TOL)
    prog = ik.get_mutable_prog()
    prog.AddBoundingBoxConstraint(lower, upper, q)
    prog.AddQuadraticErrorCost(np.eye(len(q_prev)), q_prev, q)
    prog.SetInitialGuess(q, q_prev)
    result = Solve(prog)
    if not result.is_success():
        raise PlanningError(f"InverseKinematics found no posture for gripper target {p}")
    return result.GetSolution(q)


def _point_box_distance(p, center, half):
    d = np.abs(p - center) - half
    return float(np.linalg.norm(np.maximum(d, 0.0)) + min(np.max(d), 0.0))


def _waypoints(postures, dwell, hold):
    """(names, postures): home and the targets' postures, with the dwells repeated."""
    names, out = ["home"], [postures[0]]
    for (name, _), q in zip(TARGETS, postures[1:]):
        names.append(name)
        out.append(q)
        if (dwell and name in ("at block", "place")) or (hold and name == "lift"):
            names.append(f"{name} (hold)")
            out.append(q)
    return tuple(names), np.array(out).T


def _timing(traj, names, dwell):
    """(grasp, grasp_end, release, release_end) from the waypoint times."""
    t = dict(zip(names, traj.times))
    grasp, release = t["at block"], t["place"]
    if dwell:
        return grasp, t["at block (hold)"], release, t["place (hold)"]
    return grasp, grasp, release, release


def _target_errors(plant, ctx, traj, names, tcp_offset, gripper):
    goal = dict(TARGETS)
    errs = []
    for name, t in zip(names, traj.times):
        if name in goal:
            plant.SetPositions(ctx, traj.eval(t)[0])
            p = plant.CalcPointsPositions(ctx, gripper, [0.0, 0.0, tcp_offset],
                                          plant.world_frame()).ravel()
            errs.append(float(np.linalg.norm(p - np.asarray(goal[name]))))
    return np.array(errs)


def _clearances(parts, traj, window, tcp_offset, check_dt):
    """(arm-obstacle, carried-block-obstacle distance, peak speed ratio) along the plan."""
    diagram, plant, sg, arm, scn, root, ctx, lim, gripper = parts
    obstacle = plant.GetBodyByName("obstacle", scn)
    query_port = sg.get_query_output_port()
    sg_ctx = sg.GetMyContextFromRoot(root)
    obs_center = np.array([scene.OBSTACLE_XY[0], scene.OBSTACLE_XY[1],
                           scene.TABLE_TOP_Z + scene.OBSTACLE_SIZE[2] / 2])
    obs_half = np.array(scene.OBSTACLE_SIZE) / 2
    block_radius = np.sqrt(3.0) * BLOCK_HALF      # the block's bounding sphere
    arm_clear, block_clear, speed = np.inf, np.inf, 0.0
    for t in np.arange(0.0, traj.end_time + check_dt, check_dt):
        q, v, _ = traj.eval(t)
        speed = max(speed, float(np.max(np.abs(v) / lim["velocity"])))
        plant.SetPositions(ctx, q)
        query = query_port.Eval(sg_ctx)
        insp = query.inspector()
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.3):
            a = plant.GetBodyFromFrameId(insp.GetFrameId(pair.id_A))
            b = plant.GetBodyFromFrameId(insp.GetFrameId(pair.id_B))
            if obstacle in (a, b) and arm in (a.model_instance(), b.model_instance()):
                arm_clear = min(arm_clear, pair.distance)
        if window[0] <= t <= window[1]:
            p = plant.CalcPointsPositions(ctx, gripper, [0.0, 0.0, tcp_offset],
                                          plant.world_frame()).ravel()
            block_clear = min(block_clear, _point_box_distance(p, obs_center, obs_half)
                              - block_radius)
    return float(min(arm_clear, 0.3)), float(block_clear), speed


def _plan(duration, tcp_offset, dwell, hold, check_dt, description):
    diagram, plant, sg, arm, scn = _scene_plant(description)
    root = diagram.CreateDefaultContext()
    ctx = plant.GetMyMutableContextFromRoot(root)
    lim = models.arm_limits(plant, arm, description)
    gripper = plant.GetFrameByName(description.gripper_frame, arm)
    lower, upper = lim["lower"] + LIMIT_MARGIN, lim["upper"] - LIMIT_MARGIN
    postures = [description.home]
    for _, p in TARGETS:
        postures.append(_solve_ik(plant, ctx, p, postures[-1], lower, upper, tcp_offset,
                                  gripper))
    names, W = _waypoints(postures, dwell, hold)
    floor = [hold if b == "lift (hold)" else max(1.0, dwell) if b.endswith("(hold)") else 1.0
             for b in names[1:]]
    traj = SmoothJointTrajectory.through(W, lim["velocity"], duration, min_segment=floor)
    grasp, grasp_end, release, release_end = _timing(traj, names, dwell)
    parts = (diagram, plant, sg, arm, scn, root, ctx, lim, gripper)
    arm_clear, block_clear, speed = _clearances(parts, traj, (grasp_end, release), tcp_offset,
                                                check_dt)
    return Plan(trajectory=traj, names=names, targets=np.array([p for _, p in TARGETS]),
                grasp_time=float(grasp), grasp_end=float(grasp_end), release_time=float(release),
                release_end=float(release_end), tcp_offset=float(tcp_offset),
                target_errors=_target_errors(plant, ctx, traj, names, tcp_offset, gripper),
                obstacle_clearance=arm_clear, block_clearance=block_clear,
                peak_speed_ratio=speed)


def plan_cache_dir():
    """Where plans are cached: $BAXTER_NASH_CACHE, else ~/.cache/baxter-nash/plans."""
    root = os.environ.get("BAXTER_NASH_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "baxter-nash" / "plans"


def plan_key(duration, tcp_offset, dwell, hold, check_dt, arm=models.BAXTER):
    """A hash of everything a plan depends on: its inputs, the arm (its model file, home,
    mount and tool frame), the scene's model file and the planning code itself."""
    h = hashlib.sha256()
    h.update(json.dumps([PLAN_VERSION, duration, tcp_offset, dwell, hold, check_dt,
                         [list(p) for _, p in TARGETS], list(arm.home_q), arm.mount,
                         arm.gripper_frame, arm.joint_names,
                         LIMIT_MARGIN, TARGET_TOL, DOWN_TOL]).encode())
    from baxter_nash.systems import joint_trajectory as trajectory_code
    for path in (models.model_file(arm.url), models.model_file(models.SCENE_URL),
                 Path(__file__), Path(trajectory_code.__file__)):
        h.update(path.read_bytes())
    return h.hexdigest()[:24]


def plan_arrays(plan):
    """The plan as plain arrays (what the disk cache stores and a campaign sends to its
    workers: no pydrake object)."""
    fields = {k: getattr(plan, k) for k in Plan.__dataclass_fields__ if k != "trajectory"}
    fields["names"] = np.array(fields["names"])
    return dict(times=plan.trajectory.times, waypoints=plan.trajectory.waypoints, **fields)


def plan_from_arrays(arrays):
    """The Plan of `plan_arrays`."""
    values = {k: np.asarray(v) for k, v in arrays.items()}
    traj = SmoothJointTrajectory(values.pop("times"), values.pop("waypoints"))
    names = tuple(str(n) for n in values.pop("names"))
    scalars = {k: (float(v) if v.ndim == 0 else v) for k, v in values.items()}
    return Plan(trajectory=traj, names=names, **scalars)


def _save(plan, path):
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **plan_arrays(plan))
    os.replace(tmp, path)


def _load(path):
    with np.load(path) as d:
        return plan_from_arrays({k: d[k] for k in d.files})


@functools.lru_cache(maxsize=16)
def plan_pick_and_place(duration=20.0, tcp_offset=0.0, dwell=0.0, hold=0.0, check_dt=0.01,
                        arm=models.BAXTER):
    """The task's joint trajectory for `arm` and its checks, from the disk cache when it
    has them."""
    key = plan_key(duration, tcp_offset, dwell, hold, check_dt, arm)
    path = plan_cache_dir() / f"plan-{key}.npz"
    try:
        return _load(path)
    except (OSError, KeyError, ValueError):
        pass
    plan = _plan(duration, tcp_offset, dwell, hold, check_dt, arm)
    try:
        _save(plan, path)
    except OSError:
        pass                  # an unwritable cache only costs the next run the IK
    return plan


def block_pose(plan, plant, context, t, q, arm=models.BAXTER):
    """World pose of the block at time t on the welded world: at rest, carried by the
    gripper, or placed (the replay moves only its picture)."""
    start = RigidTransform([scene.BLOCK_XY[0], scene.BLOCK_XY[1], BLOCK_Z])
    if t < plan.grasp_time:
        return start
    gripper = plant.GetFrameByName(arm.gripper_frame)
    if t > plan.release_time:
        q = plan.trajectory.eval(plan.release_time)[0]
    plant.SetPositions(context, q)
    X = plant.CalcRelativeTransform(context, plant.world_frame(), gripper)
    return RigidTransform(X.translation())
