"""The robot interface's benchmark: `robot` and `drive` as two processes in a private
network namespace (unshare -n, multicast on its loopback: nothing leaves the machine),
at each control rate, with and without a busy process on the machine; their loop timing
and message age, and the task's true tracking beside the in-process twin's at the same
rate (and at the same rate with the measured extra latency added to the twin's command
latency, whole periods)."""

from __future__ import annotations

import dataclasses
import json
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

from baxter_nash.diagrams.realtime.outputs import true_tracking

NAMESPACE = ("ip link set lo up && ip link set lo multicast on && "
             "ip route add 224.0.0.0/4 dev lo")
BUSY = f"{shlex.quote(sys.executable)} -c 'while True: pass' &\nBUSY=$!\n"


def rate_override(rate_hz):
    """The --set that runs the scenario's twin, sensors and controller at rate_hz."""
    h = 1.0 / rate_hz
    return (f"{{hardware: {{control_rate_hz: {rate_hz:g}, sensor_rate_hz: {rate_hz:g}}}, "
            f"plant_config: {{time_step: {h:g}}}}}")


def _steps(config, out, rate_hz, duration, busy):
    cli = [sys.executable, "-m", "baxter_nash.diagrams.cli"]
    common = ["--config", config, "--set", rate_override(rate_hz)]
    robot = cli + ["robot", *common, "--duration", str(duration + 30), "--out", out / "robot"]
    drive = cli + ["drive", *common, "--duration", str(duration), "--out", out / "drive"]
    q = lambda args: " ".join(shlex.quote(str(a)) for a in args)   # noqa: E731
    return ("set -u\n" + NAMESPACE + "\n" + (BUSY if busy else "")
            + f"{q(robot)} > {out}/robot.log 2>&1 &\nROBOT=$!\nsleep 0.3\n"
            + f"{q(drive)} > {out}/drive.log 2>&1\n"
            + "kill -TERM $ROBOT; wait $ROBOT\n" + ("kill $BUSY\n" if busy else ""))


def run_pair(config, rate_hz, duration, busy, work):
    """One robot-drive run; (drive.json, robot.json, true tracking)."""
    out = Path(work) / f"{rate_hz:g}hz{'-busy' if busy else ''}"
    out.mkdir(parents=True)
    script = out / "steps.sh"
    script.write_text(_steps(config, out, rate_hz, duration, busy))
    subprocess.run(["unshare", "-n", "bash", str(script)], check=True,
                   timeout=duration + 180)
    drive = json.loads((out / "drive" / "drive.json").read_text())
    robot = json.loads((out / "robot" / "robot.json").read_text())
    return drive, robot, true_tracking(out / "robot", out / "drive")


def in_process(config, rate_hz, duration, extra_latency_s=0.0):
    """The in-process twin's tracking at the same rate (and extra command latency)."""
    from baxter_nash.diagrams.run.simulate import simulate
    from baxter_nash.diagrams.scenario import load_scenario
    cfg = load_scenario(config, [rate_override(rate_hz), f"duration: {duration}"])
    h = cfg.hardware.control_period
    latency = cfg.hardware.command_latency_s + round(extra_latency_s / h) * h
    cfg = dataclasses.replace(cfg, hardware=dataclasses.replace(
        cfg.hardware, command_latency_s=latency)).validate()
    m = simulate(cfg).metrics
    return dict(command_latency_s=latency, final_error_max_rad=m["final_error_max_rad"],
                tracking_error_rms_after_settling_max_rad=max(
                    m["tracking_error_rms_after_settling_rad"].values()),
                status=m["status"]["status"])


def bench_realtime(config, rates, duration, busy_cases=(False, True)):
    """Every rate, without and with a busy process: the JSON of the benchmark."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-realtime-") as work:
        for rate in rates:
            for busy in busy_cases:
                drive, robot, true = run_pair(config, rate, duration, busy, work)
                rows.append(dict(rate_hz=rate, busy_process=busy, drive_status=drive["status"],
                                 drive_timing=drive["timing"], robot_timing=robot["timing"],
                                 message_age_ms=drive["message_age_ms"],
                                 stale_ticks=drive["ticks"]["stale"],
                                 guard_trip=drive["guard_trip"], true_tracking=true))
    twins = {}
    for rate in rates:
        same = [r for r in rows if r["rate_hz"] == rate and not r["busy_process"]]
        extra = 1e-3 * same[0]["message_age_ms"]["p50"] if same else 0.0
        twins[f"{rate:g}"] = dict(same_rate=in_process(config, rate, duration),
                                  same_latency=in_process(config, rate, duration, extra))
    best = [r["rate_hz"] for r in rows if not r["busy_process"] and r["drive_timing"]
            and r["drive_timing"]["misses_per_10k"] < 10 and r["robot_timing"]
            and r["robot_timing"]["misses_per_10k"] < 10]
    return dict(schema="baxter-nash/bench-realtime/1", config=config, duration_s=duration,
                system="robot (the twin) and drive as two processes over LCM in wall-clock "
                       "time, against the in-process twin",
                runs=rows, in_process_twin=twins,
                highest_rate_under_0_1_percent_misses_hz=max(best) if best else None,
                note="misses: ticks whose work ended after the tick was due, per 10^4 ticks "
                     "(diagrams.realtime.timing)")
