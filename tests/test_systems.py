"""Each system against its formula, in double and in AutoDiffXd (as Linearize needs)."""

import numpy as np
from pydrake.autodiffutils import ExtractValue, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Multiplexer

from baxter_nash import models
from baxter_nash.systems import (AccelerationCommand, DesiredTrajectory, NashPlayer,
                                 ScheduledNashPlayer, SmoothJointTrajectory, TrackingError)

RNG = np.random.default_rng(11)


def arm():
    plant = MultibodyPlant(0.0)
    instance = models.add_arm_model(plant)
    plant.Finalize()
    return plant, instance


def eval_port(system, port_index, inputs, t=0.0):
    ctx = system.CreateDefaultContext()
    ctx.SetTime(t)
    for k, value in enumerate(inputs):
        system.get_input_port(k).FixValue(ctx, value)
    return np.asarray(system.get_output_port(port_index).Eval(ctx))


def both_scalars(system, inputs, t=0.0, port=0):
    """The output in double, and in AutoDiffXd (values extracted): they must agree."""
    y = eval_port(system, port, inputs, t)
    ad = system.ToAutoDiffXd()
    ad_inputs = [InitializeAutoDiff(np.asarray(v, dtype=float)).ravel() for v in inputs]
    y_ad = ExtractValue(eval_port(ad, port, ad_inputs, t)).ravel()
    np.testing.assert_allclose(y_ad, y, rtol=1e-12, atol=1e-12)
    return y


def test_tracking_error_is_eqs_2_3():
    alpha = np.diag(RNG.uniform(0.5, 2.0, 7))
    q, v, qd, vd = (RNG.standard_normal(7) for _ in range(4))
    e = both_scalars(TrackingError(alpha), [np.concatenate([qd, vd, q, v])])
    np.testing.assert_allclose(e[:7], qd - q, atol=1e-15)
    np.testing.assert_allclose(e[7:], (vd - v) + alpha @ (qd - q), atol=1e-14)


def test_nash_player_constant_and_scheduled():
    K = RNG.standard_normal((7, 14))
    e = RNG.standard_normal(14)
    np.testing.assert_allclose(both_scalars(NashPlayer(K), [e]), -K @ e, atol=1e-14)
    sched = lambda t: (1.0 + t) * K              # noqa: E731
    np.testing.assert_allclose(both_scalars(ScheduledNashPlayer(sched), [e], t=2.0),
                               -3.0 * K @ e, atol=1e-13)


def test_acceleration_command_and_drakes_inverse_dynamics_are_eq_8():
    plant, instance = arm()
    q = models.ARM.home + 0.1 * RNG.standard_normal(7)
    v = RNG.standard_normal(7)
    qdd_des = RNG.standard_normal(7)
    u = [RNG.standard_normal(7), RNG.standard_normal(7)]
    command = both_scalars(AccelerationCommand(7, 2), [np.concatenate([qdd_des, *u])])
    np.testing.assert_allclose(command, qdd_des - u[0] - u[1], atol=1e-14)
    # The law as the closed loop wires it: tau = M (qdd_des - u1 - u2) + C q' + g + damping,
    # checked against the plant's own M, C, g and joint damping.
    builder = DiagramBuilder()
    acc = builder.AddSystem(AccelerationCommand(7, 2))
    mux = builder.AddSystem(Multiplexer([7, 7, 7]))
    law = builder.AddSystem(InverseDynamics(plant))
    builder.Connect(mux.get_output_port(), acc.acceleration_and_players)
    builder.Connect(acc.vdot_command, law.get_input_port_desired_acceleration())
    for k in range(3):
        builder.ExportInput(mux.get_input_port(k))
    builder.ExportInput(law.get_input_port_estimated_state())
    builder.ExportOutput(law.get_output_port())
    diagram = builder.Build()
    tau = both_scalars(diagram, [qdd_des, u[0], u[1], np.concatenate([q, v])])
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
    damping = models.arm_limits(plant, instance)["damping"]
    ref = (plant.CalcMassMatrix(ctx) @ (qdd_des - u[0] - u[1]) + plant.CalcBiasTerm(ctx)
           - plant.CalcGravityGeneralizedForces(ctx) + damping * v)
    np.testing.assert_allclose(tau, ref, rtol=1e-10, atol=1e-10)


def test_desired_trajectory_is_the_quintics_and_their_derivatives():
    W = np.array([models.ARM.home, models.ARM.home + 0.3, models.ARM.home - 0.1]).T
    traj = SmoothJointTrajectory([0.0, 4.0, 6.5], W)
    src = DesiredTrajectory(traj)
    for t in (-1.0, 0.0, 1.3, 2.0, 3.9, 4.0, 5.2, 6.5, 9.0):
        y = both_scalars(src, [], t=t)
        q, v, a = traj.eval(t)
        np.testing.assert_allclose(y[:7], q, atol=1e-12)
        np.testing.assert_allclose(y[7:14], v, atol=1e-12)
        np.testing.assert_allclose(y[14:], a, atol=1e-11)
    # Midway through a segment: q = q_a + dq/2, v = 1.875 dq / d (closed form).
    y = eval_port(src, 0, [], t=2.0)
    np.testing.assert_allclose(y[:7], models.ARM.home + 0.15, atol=1e-14)
    np.testing.assert_allclose(y[7:14], np.full(7, 1.875 * 0.3 / 4.0), atol=1e-14)
    # Led by 5 ms (latency compensation): the values of t + 5 ms.
    led = DesiredTrajectory(traj, lead=0.005)
    np.testing.assert_allclose(eval_port(led, 0, [], t=1.0),
                               np.concatenate(traj.eval(1.005)), atol=1e-12)


def test_a_trajectory_sampled_at_once_is_its_pointwise_values_to_the_bit():
    """`sample` (every time at once, which check_trajectory and the run's desired series
    use) against `eval` time by time, to the bit: before the start, at and between the
    knots, after the end; and a one-posture trajectory. Both against Drake's
    PiecewisePolynomial of the same segments' coefficients, differentiated by Drake, and
    the closed form midway: q_a + dq / 2 and 1.875 dq / d."""
    W = np.array([models.ARM.home, models.ARM.home + 0.3, models.ARM.home - 0.1]).T
    traj = SmoothJointTrajectory([0.5, 4.0, 6.5], W)
    times = [-1.0, 0.5, 0.5001, 1.3, 2.25, 3.999, 4.0, 5.2, 6.4999, 6.5, 9.0]
    Q, V, A = traj.sample(times)
    drake = traj.to_piecewise_polynomial()
    for k, t in enumerate(times):
        for got, want in zip((Q[k], V[k], A[k]), traj.eval(t)):
            assert np.array_equal(got, want), t
        np.testing.assert_allclose(np.concatenate([Q[k], V[k], A[k]]),
                                   drake.value(t).ravel(), atol=1e-12)
    np.testing.assert_allclose(Q[4], models.ARM.home + 0.15, atol=1e-15)
    np.testing.assert_allclose(V[4], np.full(7, 1.875 * 0.3 / 3.5), atol=1e-15)
    still = SmoothJointTrajectory.constant(models.ARM.home)
    Q, V, A = still.sample([0.0, 2.0])
    assert np.array_equal(Q, np.array([models.ARM.home] * 2)) and not V.any() and not A.any()
