"""One import root: the wheel of this project holds `baxter_nash` and nothing named
analysis, diagrams, models or systems at the top of site-packages."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    source = out / "source"        # built from a copy: the build writes beside its sources
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", ".venv", "outputs", "build", "*.egg-info", "__pycache__", "docs"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(out), str(source)], check=True, capture_output=True)
    (path,) = out.glob("baxter_nash-*.whl")
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        entry = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        return names, z.read(entry).decode()


def test_the_wheel_installs_one_import_root(wheel):
    wheel, _ = wheel
    tops = {name.split("/")[0] for name in wheel}
    assert tops == {"baxter_nash", next(t for t in tops if t.endswith(".dist-info"))}
    for layer in ("analysis", "diagrams", "models", "systems"):
        assert f"baxter_nash/{layer}/__init__.py" in wheel
    assert "baxter_nash/models/baxter_left_arm.urdf" in wheel     # the package data
    assert not any(name.startswith("baxter_nash/tests/") for name in wheel)


def test_the_face_names_the_run_and_the_command_is_the_cli(wheel):
    import baxter_nash
    for name in ("Scenario", "load_scenario", "build_closed_loop", "simulate"):
        assert callable(getattr(baxter_nash, name))
    _, entry_points = wheel
    assert "baxter-nash = baxter_nash.diagrams.cli:main" in entry_points
