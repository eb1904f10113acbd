"""`baxter-nash robot` and `baxter-nash drive` as two processes over LCM multicast, in a
private network namespace whose loopback carries the multicast (nothing leaves the
machine): the faults of the README's "Against a robot", each a test. Runs as root (CI
does); elsewhere it is skipped, under CI=true it fails."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from baxter_nash.diagrams.scenario import load_scenario

pytestmark = pytest.mark.wallclock     # scripts/test.sh runs these alone

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "baxter_nash.diagrams.cli"]
NAMESPACE = ("ip link set lo up && ip link set lo multicast on && "
             "ip route add 224.0.0.0/4 dev lo")


def _namespace_ok():
    if shutil.which("unshare") is None:
        return False
    done = subprocess.run(["unshare", "-n", "sh", "-c", NAMESPACE], capture_output=True)
    return done.returncode == 0


if not _namespace_ok():
    if os.environ.get("CI"):
        raise RuntimeError("the LCM tests need `unshare -n` and `ip` (run as root)")
    pytest.skip("needs a private network namespace (unshare -n, as root)",
                allow_module_level=True)


def _quote(args):
    return " ".join("'" + str(a).replace("'", "'\\''") + "'" for a in args)


def run_in_namespace(steps, tmp, timeout=180):
    """Run a shell script of `steps` (robot and drive commands, sleeps, kills) inside a
    fresh network namespace; returns its output."""
    script = tmp / "steps.sh"
    script.write_text("set -u\n" + NAMESPACE + "\ncd " + _quote([ROOT]) + "\n" + steps)
    done = subprocess.run(["unshare", "-n", "bash", str(script)], capture_output=True,
                          text=True, timeout=timeout)
    return done.stdout + done.stderr


def robot(tmp, serve, *sets):
    args = CLI + ["robot", "--config", "scenarios/realtime.yaml", "--duration", serve,
                  "--out", tmp / "robot"] + [x for s in sets for x in ("--set", s)]
    return f"{_quote(args)} > {tmp}/robot.log 2>&1 &\nROBOT=$!\n"


def drive(tmp, name, duration, *sets, background=False):
    args = CLI + ["drive", "--config", "scenarios/realtime.yaml", "--duration", duration,
                  "--out", tmp / name] + [x for s in sets for x in ("--set", s)]
    end = f" &\n{name.upper()}=$!\n" if background else "\n"
    return f"{_quote(args)} > {tmp}/{name}.log 2>&1; echo {name} exit $?{end}" \
        if not background else f"{_quote(args)} > {tmp}/{name}.log 2>&1{end}"


def _until_driving(tmp, name, timeout_s=30):
    """Wait until drive `name` has found the robot and started its task (its log says
    "driving to"): its start-up time varies with the machine's load."""
    return (f"for i in $(seq {10 * timeout_s}); do grep -q 'driving to' {tmp}/{name}.log "
            "&& break; sleep 0.1; done\n")


def finish(tmp):
    return "kill -TERM $ROBOT; wait $ROBOT; echo robot exit $?\n"


def _json(path):
    return json.loads(Path(path).read_text())


def _series(path):
    return dict(np.load(Path(path) / "timeseries.npz"))


def test_a_killed_controller_leaves_the_robot_holding_within_its_timeout(tmp_path, measured):
    out = run_in_namespace(
        robot(tmp_path, 12) + "sleep 0.3\n" + drive(tmp_path, "drive", 24, background=True)
        + "sleep 7\nkill -KILL $DRIVE\nsleep 2\n" + finish(tmp_path), tmp_path)
    report = _json(tmp_path / "robot" / "robot.json")
    holds = report["holds"]
    assert holds, out + (tmp_path / "robot.log").read_text()
    series = _series(tmp_path / "robot")
    t_mode, mode = series["t_mode"], series["mode"]
    torque_then_hold = np.nonzero((mode[:-1] == 0) & (mode[1:] == 2))[0]
    t_hold = t_mode[torque_then_hold[-1] + 1]
    last_command = holds[-1]["last_command_s"]
    period = 1.0 / 500
    measured("robot holds after the last command [s]", t_hold - last_command)
    assert 0.2 - 1e-9 <= t_hold - last_command <= 0.2 + period + 1e-9
    t, q = series["t"], series["q"]
    held = q[t > t_hold + 0.5]
    measured("drift while holding [rad]", np.abs(held - held[0]).max())
    assert np.abs(held - held[0]).max() < 0.01            # and it stays there
    assert "holding position" in (tmp_path / "robot.log").read_text()


def test_a_paused_state_stream_holds_then_tracking_resumes(tmp_path, measured):
    pause = "robot_interface: {state_faults: {pause_at_s: 5.0, pause_for_s: 0.05}}"
    out = run_in_namespace(
        robot(tmp_path, 16, pause) + "sleep 0.3\n"
        + drive(tmp_path, "drive", 24, background=True)
        + "sleep 12\nkill -TERM $DRIVE; wait $DRIVE\n" + finish(tmp_path), tmp_path)
    report = _json(tmp_path / "drive" / "drive.json")
    episodes = report["stale_episodes"]
    assert episodes, out + (tmp_path / "drive.log").read_text()
    longest = max(b - a for a, b in episodes)
    measured("the watchdog's hold during a 50 ms pause [s]", longest)
    series = _series(tmp_path / "drive")
    start, end = max(episodes, key=lambda e: e[1] - e[0])
    held = (series["t_tick"] >= start) & (series["t_tick"] <= end)
    last_before = series["stamp"][held]
    assert np.all(last_before == last_before[0])             # one state held throughout
    # The hold lasts from the held state's age passing the 20 ms timeout to the next state:
    # the gap between their (wall-clock) stamps less the timeout, plus the age a state
    # already has when sent (a sensor period: it is stamped when read), to a few 2 ms
    # ticks. The gap is about the 50 ms pause, less where a lagging robot catches up.
    gap = series["stamp"][series["t_tick"] > end][0] - last_before[0]
    measured("the gap in the states' stamps [s]", gap)
    assert 0.02 < gap <= 0.05 + 0.02
    read_age = load_scenario(str(ROOT / "scenarios/realtime.yaml")).hardware.latency_samples()[0]
    assert abs(longest - (gap - 0.02 + read_age)) <= 3 * 0.002
    after = series["t_tick"] > max(b for a, b in episodes) + 0.05
    assert np.all(series["mode"][after] == 0)                # torque mode again
    error = np.abs(series["q_des"] - series["q_measured"]).max(axis=1)
    settled = series["t"] > series["t"][0] + 2.0
    assert error[settled].max() < 0.2
    assert report["status"] == "interrupted" and report["guard_trip"] is None
    robot_changes = _json(tmp_path / "robot" / "robot.json")["mode_changes"]
    assert robot_changes[-1]["mode"] == "position (commanded)"   # SIGTERM sent the hold


def test_a_tenth_of_the_states_lost_keeps_the_error_bounded_and_reported(tmp_path, measured):
    drop = "robot_interface: {state_faults: {drop_fraction: 0.1}}"
    run_in_namespace(
        robot(tmp_path, 14, drop) + "sleep 0.3\n" + drive(tmp_path, "drive", 8)
        + finish(tmp_path), tmp_path)
    report = _json(tmp_path / "drive" / "drive.json")
    robot_report = _json(tmp_path / "robot" / "robot.json")
    sent = robot_report["served_s"] * 500
    lost = robot_report["lost_state_messages"] / sent
    measured("joint states lost, and the share the drive used", [lost,
                                                                report["state_messages_used"]])
    assert 0.08 < lost < 0.12
    assert 0.6 < report["state_messages_used"] < 0.92
    assert report["status"] == "ok"
    assert report["measured"]["tracking_error_max_rad"] < 0.2
    assert robot_report["mode_changes"][-1]["mode"] == "position (commanded)"  # the end's hold


def test_a_restarted_controller_picks_the_task_up_where_the_robot_is(tmp_path, measured):
    out = run_in_namespace(
        robot(tmp_path, 40) + "sleep 0.3\n" + drive(tmp_path, "first", 24, background=True)
        + _until_driving(tmp_path, "first") + "sleep 3\nkill -KILL $FIRST\nsleep 0.5\n"
        + drive(tmp_path, "second", 24, background=True)
        + _until_driving(tmp_path, "second") + "sleep 3\nkill -TERM $SECOND; wait $SECOND\n"
        + finish(tmp_path), tmp_path)
    second = _json(tmp_path / "second" / "drive.json")
    robot_report = _json(tmp_path / "robot" / "robot.json")
    changes = robot_report["mode_changes"]
    assert sum(c["mode"] == "torque" for c in changes) >= 2, out
    series = _series(tmp_path / "second")
    start_gap = np.abs(series["q_des"][0] - series["q_measured"][0]).max()
    measured("the second drive's start: task time [s], its distance from the arm [rad]",
             [second["task_start_s"], start_gap])
    from baxter_nash.diagrams.loop.closed_loop import scenario_plan
    plan = scenario_plan(load_scenario(str(ROOT / "scenarios/realtime.yaml")))
    to_the_start = np.abs(plan.trajectory.eval(0.0)[0] - series["q_measured"][0]).max()
    measured("the arm's distance from the task's start [rad]", to_the_start)
    assert second["task_start_s"] > 1.0                      # not back to the start
    assert start_gap < 0.1 and start_gap < to_the_start / 3  # but where the arm is
    error = np.abs(series["q_des"] - series["q_measured"]).max(axis=1)
    measured("the second drive's largest error [rad]", error.max())
    # A pull back to the start errs by the distance to it (0.39 to 0.50 rad here); the
    # twin's own tracking error over the whole task is at most 0.114 rad (`baxter-nash run
    # --config scenarios/realtime.yaml`, in process).
    assert error.max() < to_the_start / 3
