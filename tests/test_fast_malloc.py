"""scripts/fast_malloc.sh, the main job's malloc: tcmalloc where Debian's
libtcmalloc-minimal4 is installed, its refusals, and the contact world's physics the same
to the bit on either malloc (diagrams.run.allocator records which one a run had)."""

import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
WRAPPER = ROOT / "scripts" / "fast_malloc.sh"
LIBRARY = "libtcmalloc_minimal.so.4"
# The grasp starts at 4.07 s: six seconds hold the block on the table and the fingers
# closing on it, so SAP solves with contact at every step.
PROBE = """
import numpy as np
from baxter_nash.diagrams.run.allocator import malloc_in_use
from baxter_nash.diagrams.run.metrics import versions
from baxter_nash.diagrams.run.simulate import simulate
from baxter_nash.diagrams.scenario import load_scenario
r = simulate(load_scenario("scenarios/pick_and_place.yaml", ["duration: 6.0"]))
end = np.hstack([r.q[-1], r.v[-1], r.series["block_state"][-1],
                 r.series["gripper_state"][-1]])
print(malloc_in_use(), versions()["malloc"], end.tobytes().hex())
"""


@pytest.fixture(scope="module")
def tcmalloc():
    dirs = [f"/usr/lib/{platform.machine()}-linux-gnu", "/usr/lib64", "/usr/lib",
            "/usr/local/lib"]
    found = [Path(d) / LIBRARY for d in dirs if (Path(d) / LIBRARY).exists()]
    if not found:
        if os.environ.get("CI"):
            pytest.fail(f"{LIBRARY} is not installed (.ci/run installs libtcmalloc-minimal4)")
        pytest.skip(f"{LIBRARY} is not installed")
    return found[0]


def _wrapped(code, choice=None, preload=None):
    """`code` run by this Python through the wrapper, with BAXTER_NASH_MALLOC=`choice` and
    LD_PRELOAD=`preload` (each unset when None)."""
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "BAXTER_NASH_MALLOC")}
    env.update({k: v for k, v in (("BAXTER_NASH_MALLOC", choice), ("LD_PRELOAD", preload))
                if v is not None})
    return subprocess.run(["bash", str(WRAPPER), sys.executable, "-c", code], cwd=ROOT,
                          env=env, capture_output=True, text=True)


def test_the_contact_physics_is_the_same_to_the_bit_on_tcmalloc_and_on_glibc(tcmalloc):
    fast, plain = _wrapped(PROBE), _wrapped(PROBE, "glibc")
    assert fast.returncode == 0 and plain.returncode == 0, fast.stderr + plain.stderr
    fast_malloc, fast_record, fast_end = fast.stdout.split()
    plain_malloc, plain_record, plain_end = plain.stdout.split()
    assert (fast_malloc, fast_record) == ("tcmalloc", "tcmalloc")
    assert (plain_malloc, plain_record) == ("glibc", "glibc")
    assert fast_end == plain_end
    assert fast.stderr == "" and plain.stderr == ""


def test_the_preload_is_tcmalloc_and_keeps_a_preload_already_there(tcmalloc):
    code = "import os; print(os.environ.get('LD_PRELOAD', 'none'))"
    def preloaded(*args):
        return _wrapped(code, *args).stdout.split()
    assert preloaded() == [str(tcmalloc)]
    assert preloaded("tcmalloc", "libm.so.6") == [f"{tcmalloc}:libm.so.6"]
    assert preloaded("tcmalloc", f"{tcmalloc}:libm.so.6") == [f"{tcmalloc}:libm.so.6"]


def test_glibc_drops_a_tcmalloc_a_parent_preloaded(tcmalloc):
    code = ("import os; from baxter_nash.diagrams.run.allocator import malloc_in_use; "
            "print(malloc_in_use(), os.environ.get('LD_PRELOAD', 'none'))")
    assert _wrapped(code, "glibc", f"{tcmalloc}:libm.so.6").stdout.split() == ["glibc",
                                                                                "libm.so.6"]
    assert _wrapped(code, "glibc", str(tcmalloc)).stdout.split() == ["glibc", "none"]


def test_the_wrapper_refuses_a_bad_choice_and_no_command_in_one_line():
    bad = _wrapped("print('ran')", "jemalloc")
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.strip() == ("BAXTER_NASH_MALLOC: 'jemalloc' is invalid; write tcmalloc "
                                  "(the default) or glibc")
    empty = subprocess.run(["bash", str(WRAPPER)], capture_output=True, text=True)
    assert empty.returncode == 2 and len(empty.stderr.strip().splitlines()) == 1
    assert "no command given" in empty.stderr


def test_the_record_reads_the_mapped_libraries(tmp_path):
    from baxter_nash.diagrams.run.allocator import malloc_in_use
    maps = tmp_path / "maps"
    maps.write_text("7f00-7f01 r-xp 0 08:01 1 /usr/lib/x86_64-linux-gnu/libc.so.6\n")
    assert malloc_in_use(maps) == "glibc"
    maps.write_text(maps.read_text() + f"7f02-7f03 r-xp 0 08:01 2 /usr/lib/{LIBRARY}\n")
    assert malloc_in_use(maps) == "tcmalloc"
    assert malloc_in_use(tmp_path / "absent") == "unknown"


def test_run_sh_runs_the_main_job_through_the_wrapper():
    run_sh = (ROOT / "scripts" / "run.sh").read_text()
    assert "exec bash scripts/fast_malloc.sh .venv/bin/baxter-nash run" in run_sh
