"""The robot interface in one process (memq:// LCM): Baxter's torque-mode rules, the
drive's watchdog and guards, the message mapping, and robot and drive advanced together
against the in-process twin."""

import time

import drake
import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from baxter_nash.diagrams.hardware.messages import (POSITION_MODE, TORQUE_MODE,
                                                    position_command, suppress_message,
                                                    torque_command)
from baxter_nash.systems import CommandGuard, TorqueInterface
from baxter_nash.systems.command_guard import GUARD, STALE, TORQUE
from baxter_nash.systems.torque_interface import (HOLDING, POSITION, TORQUE as ROBOT_TORQUE,
                                                  decode_command, decode_header)

pytestmark = pytest.mark.wallclock     # scripts/test.sh runs these alone

N, H = 3, 0.002
KP, KD = np.array([10.0, 20.0, 30.0]), np.array([1.0, 2.0, 3.0])


def test_commands_map_to_baxters_modes():
    tau, q = np.array([1.5, -2.0, 0.25]), np.array([0.1, 0.2, 0.3])
    t = decode_command(torque_command(1234, tau).encode(), N)
    p = decode_command(position_command(1235, q).encode(), N)
    assert t[0] == 1234 and t[1] == TORQUE_MODE and np.array_equal(t[2:], tau)
    assert p[0] == 1235 and p[1] == POSITION_MODE and np.array_equal(p[2:], q)
    wrong = decode_command(torque_command(7, np.ones(N + 1)).encode(), N)
    assert wrong[1] == 0.0                       # neither: the robot ignores it
    assert decode_header(suppress_message(99, 3).encode())[0] == 99


class _Robot:
    """A lone TorqueInterface under a Simulator, its inputs fixed by the test."""

    def __init__(self, q0):
        self.system = TorqueInterface(N, H, 0.2, 0.2, KP, KD, q0)
        self.sim = Simulator(self.system)
        self.ctx = self.sim.get_mutable_context()
        self.state = np.concatenate([q0, np.zeros(N)])
        self.command(np.zeros(2 + N))
        self.suppress(0.0)
        self.measure(self.state)
        self.sim.Initialize()

    def command(self, vector):
        self.system.command.FixValue(self.ctx, vector)

    def suppress(self, utime):
        self.system.suppress.FixValue(self.ctx, [utime])

    def measure(self, x):
        self.system.measured_state.FixValue(self.ctx, x)

    def at(self, t):
        self.sim.AdvanceTo(t)
        out = lambda name: self.system.GetOutputPort(name).Eval(self.ctx)   # noqa: E731
        return out("mode")[0], out("torque"), out("gravity_gate")[0]


def test_the_robot_applies_torque_commands_and_holds_after_the_timeout():
    q0 = np.array([0.1, -0.2, 0.3])
    robot = _Robot(q0)
    mode, tau, gate = robot.at(0.01)
    assert mode == HOLDING and gate == 1.0                 # before any command: holds
    robot.measure(np.concatenate([q0 + 0.01, [0.1, 0.0, -0.1]]))
    mode, tau, _ = robot.at(0.012)
    assert np.allclose(tau, KP * -0.01 - KD * np.array([0.1, 0.0, -0.1]))
    robot.command(np.concatenate([[1.0, TORQUE_MODE], [3.0, -1.0, 0.5]]))
    mode, tau, gate = robot.at(0.02)
    assert mode == ROBOT_TORQUE and np.array_equal(tau, [3.0, -1.0, 0.5]) and gate == 1.0
    t_command = robot.system.status(robot.ctx)[1]          # when it took the command
    assert 0.012 - 1e-9 <= t_command <= 0.02
    robot.suppress(5.0)
    mode, tau, gate = robot.at(0.03)
    assert gate == 0.0                                     # suppressed in torque mode
    x = np.concatenate([q0 + 0.05, np.zeros(N)])
    robot.measure(x)
    times = np.arange(0.03, 0.3, H)
    modes = [robot.at(t)[0] for t in times]
    t_hold = times[modes.index(HOLDING)]
    assert 0.2 - 1e-9 <= t_hold - t_command <= 0.2 + H + 1e-9   # 0.2 s after the command
    mode, tau, gate = robot.at(0.31)
    assert np.allclose(tau, 0.0) and gate == 1.0           # holds where it was measured
    robot.command(np.concatenate([[2.0, POSITION_MODE], q0]))
    mode, tau, gate = robot.at(0.32)
    assert mode == POSITION and np.allclose(tau, KP * (q0 - x[:N]))


def _guard(**kw):
    args = dict(period=H, lower=-np.ones(N), upper=np.ones(N), speed_limit=np.full(N, 2.0),
                effort_limit=np.full(N, 10.0), margin=0.1, state_timeout=0.02,
                torque_rate=1000.0)
    args.update(kw)
    guard = CommandGuard(**args)
    sim = Simulator(guard)
    ctx = sim.get_mutable_context()
    return guard, sim, ctx


def _fix(guard, ctx, tau, x, age):
    guard.torque.FixValue(ctx, tau)
    guard.state.FixValue(ctx, x)
    guard.time_measured.FixValue(ctx, [time.time() - age])


def _advance(guard, sim, ctx, until, tau, x, age=0.001):
    """Tick by tick to `until`, the state's stamp renewed each tick (the age is against
    the wall clock)."""
    while ctx.get_time() < until - 1e-12:
        _fix(guard, ctx, tau, x, age)
        sim.AdvanceTo(min(ctx.get_time() + H, until))
    _fix(guard, ctx, tau, x, age)


def _sent(guard, ctx):
    msg = guard.GetOutputPort("command").Eval(ctx)
    return msg


def test_the_watchdog_holds_the_last_fresh_position_then_resumes():
    guard, sim, ctx = _guard()
    x = np.array([0.1, 0.2, 0.3, 0.0, 0.0, 0.0])
    _fix(guard, ctx, np.array([0.5, -0.5, 1.0]), x, age=0.001)
    sim.Initialize()
    _advance(guard, sim, ctx, 0.01, np.array([0.5, -0.5, 1.0]), x)
    msg = _sent(guard, ctx)
    assert msg.num_torques == N and np.allclose(msg.joint_torque, [0.5, -0.5, 1.0])
    stale_ticks = 0
    for k in range(1, 6):                                                   # stale
        _advance(guard, sim, ctx, 0.01 + k * H, np.array([0.5, -0.5, 1.0]), x + 0.05, age=0.5)
        stale_ticks += guard.GetOutputPort("mode").Eval(ctx)[0] == STALE
        assert abs(guard.GetOutputPort("message_age").Eval(ctx)[0] - 0.5) < 0.05
    msg = _sent(guard, ctx)
    assert guard.GetOutputPort("mode").Eval(ctx)[0] == STALE
    assert msg.num_torques == 0 and np.allclose(msg.joint_position, x[:N])
    _advance(guard, sim, ctx, 0.03, np.array([0.5, -0.5, 1.0]), x)       # fresh again
    assert guard.GetOutputPort("mode").Eval(ctx)[0] == TORQUE
    assert stale_ticks >= 4


def test_the_torque_rate_and_effort_limits():
    guard, sim, ctx = _guard()
    x = np.zeros(2 * N)
    _fix(guard, ctx, np.array([50.0, -50.0, 0.5]), x, age=0.001)
    sim.Initialize()
    sent = []
    for k in range(1, 8):
        _advance(guard, sim, ctx, k * H, np.array([50.0, -50.0, 0.5]), x)
        sent.append(guard.GetOutputPort("torque_sent").Eval(ctx).copy())
    steps = np.abs(np.diff(np.array(sent), axis=0))
    assert steps.max() <= 1000.0 * H + 1e-12                              # 2 N m a tick
    _advance(guard, sim, ctx, 0.2, np.array([50.0, -50.0, 0.5]), x)
    assert np.allclose(guard.GetOutputPort("torque_sent").Eval(ctx), [10.0, -10.0, 0.5])


@pytest.mark.parametrize("bad, reason", [
    (np.array([0.95, 0.0, 0.0, 0.0, 0.0, 0.0]), "joint limit"),          # within 0.1
    (np.array([0.0, 0.0, 0.0, 0.0, 2.5, 0.0]), "speed limit"),
    (np.array([0.0, np.nan, 0.0, 0.0, 0.0, 0.0]), "state not finite")])
def test_a_guard_trips_and_holds_for_the_rest_of_the_run(bad, reason):
    guard, sim, ctx = _guard()
    good = np.zeros(2 * N)
    _fix(guard, ctx, np.ones(N), good, age=0.001)
    sim.Initialize()
    _advance(guard, sim, ctx, 0.01, np.ones(N), good)
    _advance(guard, sim, ctx, 0.02, np.ones(N), bad)
    _advance(guard, sim, ctx, 0.05, np.ones(N), good)                     # fine again
    trip = guard.trip(ctx)
    assert guard.GetOutputPort("mode").Eval(ctx)[0] == GUARD
    assert trip[1] == reason and abs(trip[0] - 0.012) < H + 1e-9
    msg = _sent(guard, ctx)
    assert msg.num_torques == 0 and np.allclose(msg.joint_position, good[:N])


def test_robot_and_drive_together_track_as_the_in_process_twin(measured):
    """Robot and drive on one memq:// LCM, advanced in turn a control period at a time
    (no wire delay): the arm follows the in-process twin's run of the same scenario."""
    from baxter_nash.diagrams.realtime.drive import build_drive, wait_for_state
    from baxter_nash.diagrams.realtime.robot import build_robot
    from baxter_nash.diagrams.realtime.runner import make_simulator
    from baxter_nash.diagrams.run.simulate import simulate
    from baxter_nash.diagrams.scenario import load_scenario
    T = 2.0
    cfg = load_scenario("scenarios/realtime.yaml", [
        f"duration: {T}", "robot_interface: {lcm_url: 'memq://', wait_for_robot_s: 0.0}"])
    lcm = DrakeLcm("memq://")
    h = cfg.hardware.control_period
    robot = build_robot(cfg, lcm, T + 1)
    rsim = make_simulator(robot, cfg.seed)
    rsim.Initialize()
    first = wait_for_state(lcm, cfg.robot_interface.channels.state, cfg.n_joints, 5.0,
                           lambda: rsim.AdvanceTo(rsim.get_context().get_time() + h))
    drive = build_drive(cfg, lcm, first)
    assert drive.start == 0.0                  # the robot is at the start of the task
    dsim = make_simulator(drive, cfg.seed)
    dsim.Initialize()
    r0 = rsim.get_context().get_time()
    for k in range(1, int(round(T / h)) + 1):
        dsim.AdvanceTo(k * h)
        rsim.AdvanceTo(r0 + k * h)
    log = robot.loggers["state"].FindLog(rsim.get_context())
    t, q = log.sample_times() - r0, log.data()[:cfg.n_joints].T
    twin = simulate(cfg)
    q_two = np.column_stack([np.interp(twin.t, t, q[:, j]) for j in range(cfg.n_joints)])
    gap = np.abs(q_two - twin.q).max()
    measured("max |q_two_processes - q_in_process| over 2 s [rad]", gap)
    assert gap < 0.01
    assert gap < 0.2 * np.abs(twin.q_des - twin.q).max()


@pytest.mark.parametrize("faults", ["", "state_faults: {pause_at_s: 10.0, pause_for_s: 0.1}"],
                         ids=["drake_sender", "fault_injecting_publisher"])
def test_a_joint_state_is_stamped_with_the_instant_it_was_read(faults):
    """Noise-free sensors: the state published at t (the k-th message, t = k h) is the
    plant's true position at t - h exactly, and its stamp is that instant, one sensor
    period before it was sent (the receipt, in this process, follows at once)."""
    from baxter_nash.diagrams.realtime.robot import build_robot
    from baxter_nash.diagrams.realtime.runner import make_simulator
    from baxter_nash.diagrams.scenario import load_scenario
    cfg = load_scenario("scenarios/realtime.yaml", [
        "duration: 1.0", "log_period: 0.002",
        f"robot_interface: {{lcm_url: 'memq://', wait_for_robot_s: 0.0, {faults}}}",
        "hardware: {position_noise_rad: 0.0, encoder_ticks: 0, backlash_rad: [0, 0, 0, 0, 0, "
        "0, 0]}"])
    h, (age, _) = cfg.hardware.sensor_period, cfg.hardware.latency_samples()
    assert age == h
    lcm = DrakeLcm("memq://")
    robot = build_robot(cfg, lcm, 2.0)
    received = []
    lcm.Subscribe(cfg.robot_interface.channels.state, lambda data: received.append(
        (drake.lcmt_iiwa_status.decode(data), time.time())))
    sim = make_simulator(robot, cfg.seed)
    sim.Initialize()
    for k in range(1, 101):
        sim.AdvanceTo(k * h)
        lcm.HandleSubscriptions(0)
    log = robot.loggers["state"].FindLog(sim.get_context())
    t, q = log.sample_times(), log.data()[:cfg.n_joints].T
    assert len(received) == 101 and np.allclose(np.diff(t), h)      # at 0, h, ..., 100 h
    for k, (msg, _) in enumerate(received[1:], start=1):
        read = np.flatnonzero(np.isclose(t, k * h - age))[0]
        assert np.array_equal(msg.joint_position_measured, q[read]), k
    waited = np.array([arrived - msg.utime * 1e-6 for msg, arrived in received])
    assert np.all(waited >= age - 1e-5) and np.median(waited) < age + 0.005, waited
