"""Headless Meshcat recording of a run, saved as a self-contained replay.html.

The recording shows the simulated arm and the scene, a translucent "ghost" arm posed
at q_des (a second, visual-only plant driven by the desired trajectory), and the
block, which rests on the table, travels with the gripper between grasp and release,
and stays on the place marker after release.

A world simulated with its geometry (the contact world) is recorded while it runs,
with its contact forces. The welded world is simulated without geometry (nothing in it
collides), so its run is drawn afterwards from the logs: a drawing plant with the same
arm and scene is posed at each logged frame and published at that frame's time.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (Box, Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba,
                              SceneGraph)
from pydrake.math import RigidTransform
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.trajectories import PiecewisePolynomial

from baxter_nash import models
from baxter_nash.models import generate as scene

REPLAY_FPS = 20.0
GRID_Z = scene.TABLE_TOP_Z - scene.TABLE_SIZE[2]   # the grid under the table, not above it
GHOST_COLOR = Rgba(0.25, 0.6, 1.0, 0.25)      # translucent blue: the arm at q_des
GHOST_INFLATION = 1.15                          # ghost radii, so it sheathes a tracking arm
BLOCK_PATH = "/carried_block"


def _ghost_urdf(arm):
    """The arm's URDF without colours (so the ghost colour applies) and without the torso.

    Its cylinders are a little wider than the arm's, so that while the arm tracks well
    the ghost shows as a sheath around it instead of flickering through its surface.
    """
    tree = ET.parse(models.model_file(arm.url))
    root = tree.getroot()
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            if link.get("name") == "torso":
                link.remove(visual)
            else:
                for material in list(visual.findall("material")):
                    visual.remove(material)
                for cyl in visual.iter("cylinder"):
                    cyl.set("radius", repr(float(cyl.get("radius")) * GHOST_INFLATION))
        for collision in list(link.findall("collision")):
            link.remove(collision)
    for material in list(root.findall("material")):
        root.remove(material)
    return ET.tostring(root, encoding="unicode")


@dataclass
class Visualization:
    """Visualisers recording a run as it is simulated."""

    meshcat: Meshcat
    robot_visualizer: MeshcatVisualizer
    ghost_visualizer: MeshcatVisualizer
    ghost_plant: MultibodyPlant


@dataclass
class LoggedReplay:
    """A run to draw after it ends, from its logs (a world simulated without geometry)."""

    meshcat: Meshcat


def visualize(builder, world, meshcat, q_desired):
    """Record while simulating when the world has geometry; else draw from the logs."""
    if world.scene_graph is None:
        return LoggedReplay(meshcat)
    return add_visualization(builder, world, meshcat, q_desired)


def start_meshcat():
    """A Meshcat server on localhost (Drake picks a free port from 7000)."""
    return Meshcat()


def add_visualization(builder, world, meshcat, q_desired):
    """Visualisers for the arm and scene, the ghost arm at q_des, and (contact world)
    the contact forces as arrows (Drake's ContactVisualizer)."""
    period = 1.0 / REPLAY_FPS
    robot = MeshcatVisualizer.AddToBuilder(
        builder, world.scene_graph, meshcat, MeshcatVisualizerParams(publish_period=period,
                                                                     prefix="robot"))
    if world.gripper is not None:
        ContactVisualizer.AddToBuilder(builder, world.plant, meshcat, ContactVisualizerParams(
            publish_period=period, newtons_per_meter=100.0))
    ghost_sg = builder.AddNamedSystem("ghost_scene_graph", SceneGraph())
    ghost_plant = MultibodyPlant(0.0)
    ghost_plant.RegisterAsSourceForSceneGraph(ghost_sg)
    ghost = Parser(ghost_plant).AddModelsFromString(_ghost_urdf(world.description), "urdf")[0]
    models.weld_at_mount(ghost_plant, ghost, world.description)
    ghost_plant.Finalize()
    to_pose = builder.AddNamedSystem("ghost_pose", MultibodyPositionToGeometryPose(ghost_plant))
    builder.Connect(q_desired, to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(),
                    ghost_sg.get_source_pose_port(ghost_plant.get_source_id()))
    ghost = MeshcatVisualizer.AddToBuilder(
        builder, ghost_sg, meshcat, MeshcatVisualizerParams(
            publish_period=period, prefix="ghost", default_color=GHOST_COLOR))
    return Visualization(meshcat, robot, ghost, ghost_plant)


def start_recording(visualization):
    visualization.meshcat.StartRecording(frames_per_second=REPLAY_FPS,
                                         set_visualizations_while_recording=False)


def drawing_of(scenario, meshcat, t, q_des):
    """The run's arm and scene, with geometry, and the ghost fed from the logged q_des:
    (diagram, its plant, the arm) to pose frame by frame."""
    from baxter_nash.diagrams.world.welded import add_welded_world
    builder = DiagramBuilder()
    world = add_welded_world(builder, scenario, geometry=True)
    ghost_path = builder.AddNamedSystem("logged_q_des", TrajectorySource(
        PiecewisePolynomial.FirstOrderHold(t, q_des.T)))
    add_visualization(builder, world, meshcat, ghost_path.get_output_port())
    return builder.Build(), world.plant, world.arm


def replay_frames(t_logged):
    """(time, index of the logged sample nearest to it) of each replay frame."""
    for t in np.arange(0.0, t_logged[-1] + 1e-9, 1.0 / REPLAY_FPS):
        yield float(t), int(np.argmin(np.abs(t_logged - t)))


def draw_logged(meshcat, scenario, result):
    """Record the logged run: the arm at the logged q, the ghost at q_des, each replay
    frame at its own time (the logged sample nearest to it)."""
    diagram, plant, arm = drawing_of(scenario, meshcat, result.t, result.q_des)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    meshcat.StartRecording(frames_per_second=REPLAY_FPS, set_visualizations_while_recording=False)
    for t, k in replay_frames(result.t):
        context.SetTime(t)
        plant.SetPositions(plant_context, arm, result.q[k])
        diagram.ForcedPublish(context)


def finish_replay(loop, result, path):
    """Record the block's motion, stop recording and write the static HTML to `path`."""
    meshcat = loop.visualization.meshcat
    plan = loop.plan
    if isinstance(loop.visualization, LoggedReplay):
        draw_logged(meshcat, loop.scenario, result)
    if loop.world_parts.gripper is None:       # the welded world: move the block's picture
        _script_block(meshcat, loop, result, plan)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    meshcat.SetProperty("/Axes", "visible", False)
    meshcat.SetTransform("/Grid", RigidTransform([0.0, 0.0, GRID_Z]))
    meshcat.SetCameraPose(np.array([1.9, -0.6, 0.7]), np.array([0.55, 0.35, -0.05]))
    html = meshcat.StaticHtml()
    with open(path, "w") as f:
        f.write(html)
    return path


def _script_block(meshcat, loop, result, plan):
    """The welded block's picture: resting, carried with the gripper, then placed."""
    meshcat.SetObject(BLOCK_PATH, Box(*(3 * [scene.BLOCK_SIZE])), Rgba(0.95, 0.75, 0.1, 1.0))
    meshcat.SetProperty("/drake/robot/pick_and_place_scene/block", "visible", False)
    if plan is None:
        return
    from baxter_nash.diagrams.loop.task import block_pose
    plant = loop.plant
    ctx = plant.CreateDefaultContext()
    for t, k in replay_frames(result.t):
        X = block_pose(plan, plant, ctx, t, result.q[k], loop.world_parts.description)
        meshcat.SetTransform(BLOCK_PATH, X, time_in_recording=t)
