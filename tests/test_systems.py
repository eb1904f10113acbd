"""Each LeafSystem against its formula, in double and in AutoDiffXd."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractValue, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant

import models
from systems import (DesiredTrajectory, GameCost, NashPlayer, NashTorqueLaw,
                     SmoothJointTrajectory, TrackingError)

RNG = np.random.default_rng(11)


def arm():
    plant = MultibodyPlant(0.0)
    instance = models.add_baxter_arm(plant)
    plant.Finalize()
    return plant, instance


def eval_port(system, port, inputs, t=0.0, state=None):
    ctx = system.CreateDefaultContext()
    ctx.SetTime(t)
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(ctx, value)
    if state is not None:
        ctx.SetContinuousState(state)
    return system.GetOutputPort(port).Eval(ctx)


def both_scalars(system, port, inputs, **kw):
    """The output in double, and in AutoDiffXd (values extracted): they must agree."""
    y = np.asarray(eval_port(system, port, inputs, **kw))
    ad = system.ToAutoDiffXd()
    ad_inputs = {k: InitializeAutoDiff(np.asarray(v, dtype=float)).ravel() for k, v in inputs.items()}
    y_ad = ExtractValue(np.asarray(eval_port(ad, port, ad_inputs, **kw))).ravel()
    np.testing.assert_allclose(y_ad, y, rtol=1e-12, atol=1e-12)
    return y


def test_tracking_error_is_eqs_2_3():
    alpha = np.diag(RNG.uniform(0.5, 2.0, 7))
    q, v, qd, vd = (RNG.standard_normal(7) for _ in range(4))
    e = both_scalars(TrackingError(alpha), "e",
                     {"state": np.concatenate([q, v]), "q_desired": qd, "v_desired": vd})
    np.testing.assert_allclose(e[:7], qd - q)
    np.testing.assert_allclose(e[7:], (vd - v) + alpha @ (qd - q))


def test_nash_player_constant_and_scheduled():
    K = RNG.standard_normal((7, 14))
    e = RNG.standard_normal(14)
    np.testing.assert_allclose(both_scalars(NashPlayer(K), "u", {"e": e}), -K @ e)
    sched = lambda t: (1.0 + t) * K
    np.testing.assert_allclose(both_scalars(NashPlayer(sched), "u", {"e": e}, t=2.0),
                               -3.0 * K @ e)


def test_torque_law_is_computed_torque_with_damping():
    plant, instance = arm()
    ctx = plant.CreateDefaultContext()
    q = models.HOME_Q + 0.1 * RNG.standard_normal(7)
    v = RNG.standard_normal(7)
    qdd_des = RNG.standard_normal(7)
    u = [RNG.standard_normal(7), RNG.standard_normal(7)]
    law = NashTorqueLaw(plant, 2)
    tau = both_scalars(law, "tau", {"state": np.concatenate([q, v]), "vdot_desired": qdd_des,
                                    "u0": u[0], "u1": u[1]})
    plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
    damping = models.arm_limits(plant, instance)["damping"]
    ref = (plant.CalcMassMatrix(ctx) @ (qdd_des - u[0] - u[1]) + plant.CalcBiasTerm(ctx)
           - plant.CalcGravityGeneralizedForces(ctx) + damping * v)
    np.testing.assert_allclose(tau, ref, rtol=1e-10, atol=1e-10)
    limits = models.arm_limits(plant, instance)["effort"]
    clipped = NashTorqueLaw(plant, 2, effort_limit=0.01 * limits)
    inputs = {"state": np.concatenate([q, v]), "vdot_desired": qdd_des, "u0": u[0], "u1": u[1]}
    np.testing.assert_allclose(both_scalars(clipped, "tau", inputs),
                               np.clip(ref, -0.01 * limits, 0.01 * limits))
    assert eval_port(clipped, "saturated", inputs)[0] == 1.0


def test_game_cost_rates_are_eqs_13_14():
    Q = [np.diag(RNG.uniform(0, 2, 14)) for _ in range(2)]
    R = [[np.eye(7) * (i + j + 1) for j in range(2)] for i in range(2)]
    cost = GameCost(Q, R)
    e, u0, u1 = RNG.standard_normal(14), RNG.standard_normal(7), RNG.standard_normal(7)
    for system in (cost, cost.ToAutoDiffXd()):
        ctx = system.CreateDefaultContext()
        scalar = AutoDiffXd if system is not cost else float
        for name, val in (("e", e), ("u0", u0), ("u1", u1)):
            system.GetInputPort(name).FixValue(ctx, np.array([scalar(x) for x in val]))
        rates = system.EvalTimeDerivatives(ctx).CopyToVector()
        if scalar is AutoDiffXd:
            rates = ExtractValue(rates).ravel()
        for i in range(2):
            ref = 0.5 * (e @ Q[i] @ e + u0 @ R[i][0] @ u0 + u1 @ R[i][1] @ u1)
            assert rates[i] == pytest.approx(ref, rel=1e-12)


def test_desired_trajectory_ports_share_one_evaluation():
    W = np.array([models.HOME_Q, models.HOME_Q + 0.3]).T
    traj = SmoothJointTrajectory([0.0, 4.0], W)
    src = DesiredTrajectory(traj)
    for t in (0.0, 1.3, 2.0, 3.9, 5.0):
        q, v, a = traj.eval(t)
        np.testing.assert_allclose(eval_port(src, "q_desired", {}, t=t), q)
        np.testing.assert_allclose(eval_port(src, "v_desired", {}, t=t), v)
        np.testing.assert_allclose(eval_port(src, "vdot_desired", {}, t=t), a)
    # Midway through a segment: q = q_a + dq/2, v = 1.875 dq / d.
    q, v, _ = traj.eval(2.0)
    np.testing.assert_allclose(q, models.HOME_Q + 0.15)
    np.testing.assert_allclose(v, np.full(7, 1.875 * 0.3 / 4.0))
