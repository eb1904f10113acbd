"""The pick-and-place task: gripper targets -> IK joint waypoints -> a C2 joint trajectory.

Targets (gripper point, world frame): above the block, at the block, lift, over the
obstacle, above the place marker, place, retreat; the gripper's z axis points down.
Each is solved by Drake's InverseKinematics from the previous posture (joint limits
with a margin, least joint motion). The trajectory is then checked by forward
kinematics: every target within 1 cm, and the arm and the carried block at least
5 cm from the obstacle at every sampled instant.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve
from pydrake.systems.framework import DiagramBuilder

import models
from models import generate as scene
from systems import SmoothJointTrajectory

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
GRASP, RELEASE = 2, 6          # waypoint indices (0 is home) of grasp and release
LIMIT_MARGIN = 0.1             # rad kept from every joint limit
TARGET_TOL = 2e-4              # m, IK position tolerance (the check asks for 1 cm)
DOWN_TOL = 0.02                # rad between the gripper z axis and the world -z


class PlanningError(RuntimeError):
    pass


@dataclass
class Plan:
    trajectory: SmoothJointTrajectory
    names: tuple                   # "home" and the target names, per waypoint
    targets: np.ndarray            # (n_targets, 3) gripper targets
    grasp_time: float
    release_time: float
    target_errors: np.ndarray      # m, FK distance from each target at its waypoint time
    obstacle_clearance: float      # m, smallest arm-obstacle distance along the trajectory
    block_clearance: float         # m, smallest carried-block-obstacle distance (lower bound)
    peak_speed_ratio: float        # max |v_k| / v_limit_k along the trajectory


def _scene_plant():
    builder = DiagramBuilder()
    plant, scene_graph, arm, scn = models.add_arm_and_scene(builder)
    diagram = builder.Build()
    return diagram, plant, scene_graph, arm, scn


def _solve_ik(plant, context, target, q_prev, lower, upper):
    ik = InverseKinematics(plant, context, with_joint_limits=False)
    q = ik.q()
    gripper = plant.GetFrameByName(models.ARM.gripper_frame)
    p = np.asarray(target)
    ik.AddPositionConstraint(gripper, np.zeros(3), plant.world_frame(),
                             p - TARGET_TOL, p + TARGET_TOL)
    ik.AddAngleBetweenVectorsConstraint(plant.world_frame(), np.array([0.0, 0.0, -1.0]),
                                        gripper, np.array([0.0, 0.0, 1.0]), 0.0, DOWN_TOL)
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


@functools.lru_cache(maxsize=8)
def plan_pick_and_place(duration=20.0, check_dt=0.01):
    """The task's joint trajectory and its forward-kinematics checks (cached per duration)."""
    diagram, plant, sg, arm, scn = _scene_plant()
    root = diagram.CreateDefaultContext()
    ctx = plant.GetMyMutableContextFromRoot(root)
    lim = models.arm_limits(plant, arm)
    lower, upper = lim["lower"] + LIMIT_MARGIN, lim["upper"] - LIMIT_MARGIN
    qs = [models.ARM.home]
    for _, p in TARGETS:
        qs.append(_solve_ik(plant, ctx, p, qs[-1], lower, upper))
    traj = SmoothJointTrajectory.through(np.array(qs).T, lim["velocity"], duration)
    names = ("home",) + tuple(n for n, _ in TARGETS)
    targets = np.array([p for _, p in TARGETS])
    gripper = plant.GetFrameByName(models.ARM.gripper_frame)

    errs = []
    for k, t in enumerate(traj.times[1:], start=1):
        plant.SetPositions(ctx, traj.eval(t)[0])
        X = plant.CalcRelativeTransform(ctx, plant.world_frame(), gripper)
        errs.append(float(np.linalg.norm(X.translation() - targets[k - 1])))

    obstacle = plant.GetBodyByName("obstacle", scn)
    query_port = sg.get_query_output_port()
    sg_ctx = sg.GetMyContextFromRoot(root)
    obs_center = np.array([scene.OBSTACLE_XY[0], scene.OBSTACLE_XY[1],
                           scene.TABLE_TOP_Z + scene.OBSTACLE_SIZE[2] / 2])
    obs_half = np.array(scene.OBSTACLE_SIZE) / 2
    block_radius = np.sqrt(3.0) * BLOCK_HALF      # the block's bounding sphere
    t_grasp, t_release = traj.times[GRASP], traj.times[RELEASE]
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
        if t_grasp <= t <= t_release:
            X = plant.CalcRelativeTransform(ctx, plant.world_frame(), gripper)
            block_clear = min(block_clear, _point_box_distance(X.translation(), obs_center,
                                                               obs_half) - block_radius)
    return Plan(trajectory=traj, names=names, targets=targets, grasp_time=float(t_grasp),
                release_time=float(t_release), target_errors=np.array(errs),
                obstacle_clearance=float(min(arm_clear, 0.3)),
                block_clearance=float(block_clear), peak_speed_ratio=speed)


def block_pose(plan, plant, context, t, q):
    """World pose of the block at time t: at rest, carried by the gripper, or placed."""
    start = RigidTransform([scene.BLOCK_XY[0], scene.BLOCK_XY[1], BLOCK_Z])
    if t < plan.grasp_time:
        return start
    gripper = plant.GetFrameByName(models.ARM.gripper_frame)
    if t > plan.release_time:
        q = plan.trajectory.eval(plan.release_time)[0]
    plant.SetPositions(context, q)
    X = plant.CalcRelativeTransform(context, plant.world_frame(), gripper)
    return RigidTransform(X.translation())
