"""The Meshcat replay: self-contained, small, and it draws the arm (headless Chromium)."""

import os
import shutil
import subprocess

import matplotlib.image as mpimg
import numpy as np
import pytest

from baxter_nash import diagrams, models
from baxter_nash.diagrams.loop import replay
from baxter_nash.diagrams.loop.task import block_pose
from baxter_nash.models import generate as scene


@pytest.fixture(scope="module")
def replay_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("replay")
    meshcat = replay.start_meshcat()
    result = diagrams.simulate(diagrams.Scenario(), meshcat=meshcat)
    path = replay.finish_replay(result.loop, result, d / "replay.html")
    return result, path


def test_replay_is_self_contained_and_small(replay_run):
    result, path = replay_run
    size = os.path.getsize(path)
    assert result.t[-1] >= 20.0 and size <= 10e6, size
    html = path.read_text()
    assert "<script src=\"http" not in html and "<link href=\"http" not in html
    assert 'src="http' not in html and "src='http" not in html
    # The welded world runs without geometry and is drawn from its logs afterwards, by
    # the arm and scene with geometry and the ghost arm, a second visualiser fed by the
    # logged desired trajectory, in a translucent colour of its own (its model carries
    # no colours, no torso).
    assert result.loop.world_parts.scene_graph is None
    assert isinstance(result.loop.visualization, replay.LoggedReplay)
    drawing, _, _ = replay.drawing_of(result.scenario, replay.start_meshcat(), result.t,
                                      result.q_des)
    names = [s.get_name() for s in drawing.GetSystems()]
    assert "logged_q_des" in names and "ghost_pose" in names and "scene_graph" in names
    assert replay.GHOST_COLOR.a() < 1.0
    urdf = replay._ghost_urdf(models.BAXTER)
    assert "<material" not in urdf and "torso_visual" not in urdf and "<collision" not in urdf
    assert urdf.count("<visual") >= 10


def test_block_rests_travels_and_stays_placed(replay_run):
    result, _ = replay_run
    h = result.loop
    plan = h.plan
    ctx = h.plant.CreateDefaultContext()
    start = np.array([scene.BLOCK_XY[0], scene.BLOCK_XY[1]])
    place = np.array([scene.PLACE_XY[0], scene.PLACE_XY[1]])

    def xy(t):
        k = int(np.argmin(np.abs(result.t - t)))
        return block_pose(plan, h.plant, ctx, t, result.q[k]).translation()

    assert np.allclose(xy(0.5)[:2], start)
    mid = xy(0.5 * (plan.grasp_time + plan.release_time))
    assert mid[2] > scene.TABLE_TOP_Z + scene.OBSTACLE_SIZE[2]     # carried over the obstacle
    assert np.linalg.norm(xy(result.t[-1])[:2] - place) < 0.01


def _chromium():
    exe = shutil.which("chromium")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/run installs Debian's chromium)")
        pytest.skip("chromium is not installed")
    return exe


def _screenshot(exe, html, png, profile):
    cmd = [exe, "--headless", "--no-sandbox", "--use-angle=swiftshader",
           "--enable-unsafe-swiftshader", f"--user-data-dir={profile}", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--window-size=800,600", "--virtual-time-budget=6000", f"--screenshot={png}",
           f"file://{html}"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=180)
    return mpimg.imread(png)[..., :3]


def _red(img):
    """Baxter's dark-red links (also seen through the translucent blue ghost)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 0.2) & (r > 1.6 * g) & (r > 1.2 * b)


def test_chromium_draws_the_arm(replay_run, tmp_path):
    exe = _chromium()
    _, path = replay_run
    from pydrake.geometry import Meshcat
    empty = Meshcat()
    empty.SetProperty("/Axes", "visible", False)
    empty.SetCameraPose(np.array([1.9, -0.6, 0.7]), np.array([0.55, 0.35, -0.05]))
    empty_html = tmp_path / "empty.html"
    empty_html.write_text(empty.StaticHtml())
    shot = _screenshot(exe, path, tmp_path / "replay.png", tmp_path / "p1")
    blank = _screenshot(exe, empty_html, tmp_path / "empty.png", tmp_path / "p2")
    assert shot.shape == blank.shape
    red = _red(shot)
    assert red.mean() > 0.005, "no arm-coloured pixels in the replay"
    assert _red(blank).mean() < 1e-4
    # Where the arm is drawn, the picture differs from the empty scene.
    assert np.mean(np.abs(shot[red] - blank[red])) > 0.2
