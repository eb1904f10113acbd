"""Stability of the twin's sampled, delayed loop: Drake's linearisation of the discrete-time
loop against the exact discretisation of the error system (analysis.sampled).

Drake linearises a discrete-time loop only when it is single-rate (one periodic update
for every discrete state) and differentiable: the plant discrete at the control period,
the sensors at it or off. Encoders (quantisation has no derivative), position noise
(random), backlash (not differentiable at the play's edges) and Coulomb friction (whose
smoothing would linearise to a damping it has only at creeping speeds) are left out of
the linearised loop, and the report says so. Drake's `Linearize` itself takes only a
difference-equation system with one discrete state group; the twin's loop, with its
command hold and sensors, has several, so its update is differentiated in AutoDiffXd
instead (analysis.linearization.discrete_update_jacobian): the same map the Simulator
steps.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baxter_nash.analysis import linearization as lin
from baxter_nash.analysis import sampled
from baxter_nash.systems import SmoothJointTrajectory

from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
from baxter_nash.diagrams.stability.delay_check import check_margin

LEFT_OUT = (("encoder_ticks", 0, "encoders (quantisation has no derivative)"),
            ("position_noise_rad", 0.0, "position noise (random)"),
            ("backlash_rad", [], "backlash (not differentiable at the play's edges)"),
            ("coulomb_friction_nm", [], "Coulomb friction (its tanh smoothing would count "
             "as a viscous damping F_c / friction_smoothing_rad_s, which it has only below "
             "that speed)"))


def why_not(scenario):
    """Why Drake cannot linearise this twin's discrete-time loop, or None."""
    hw = scenario.hardware
    h = hw.control_period
    if not h:
        return "the controller is continuous (hardware.control_rate_hz is 0): no sampled loop"
    if not scenario.plant_config.time_step:
        return ("the plant is continuous and the controller discrete: a hybrid loop, which "
                "Drake linearises neither way; set plant_config.time_step to the control "
                "period")
    if hw.sensing and abs(hw.sensor_period - h) > 1e-12:
        return (f"two rates (control {1 / h:g} Hz, sensors {hw.sensor_rate_hz:g} Hz): Drake "
                "linearises single-rate loops only")
    return None


def smooth_part(scenario):
    """(scenario, left-out effects): the twin without its non-differentiable effects."""
    hw = scenario.hardware
    left = [why for name, off, why in LEFT_OUT if getattr(hw, name) and getattr(hw, name) != off]
    changes = {name: off for name, off, _ in LEFT_OUT}
    return dataclasses.replace(scenario, hardware=dataclasses.replace(hw, **changes)), left


def _pinned_fill(loop, ctx, x_plant, steps):
    """The discrete state with every queue filled by iterating the update with the plant
    pinned at x_plant (holds and delays then hold the steady command)."""
    xd = lin.discrete_state(ctx)
    m = x_plant.size
    for _ in range(steps):
        xd = lin.discrete_update(loop.diagram, ctx, xd)
        xd[:m] = x_plant
    return xd


def discrete_equilibrium(loop, ctx, q_guess, iterations=12):
    """The discrete loop's fixed point near q_guess at rest, by Newton's method on
    x -> update(x) - x with Drake's AutoDiffXd Jacobian; returns (x, residual)."""
    n = loop.n
    x_plant = np.concatenate([q_guess, np.zeros(n)])
    xd = _pinned_fill(loop, ctx, x_plant, 64)
    work = ctx.Clone()
    for _ in range(iterations):
        lin.set_discrete_state(work, xd)
        F = lin.discrete_update(loop.diagram, work) - xd
        if np.max(np.abs(F)) < 1e-12:
            break
        J = lin.discrete_update_jacobian(loop.diagram, work) - np.eye(xd.size)
        xd = xd - np.linalg.lstsq(J, F, rcond=None)[0]
    lin.set_discrete_state(work, xd)
    return work, float(np.max(np.abs(lin.discrete_update(loop.diagram, work) - xd)))


def _hold_indices(loop, ctx):
    """Where the command hold's state (one period of command latency) sits in the
    loop's discrete state vector."""
    hold = loop.hardware.twin.GetSubsystemByName("command_hold")
    sub = hold.GetMyMutableContextFromRoot(ctx)
    before = lin.discrete_state(ctx)
    saved = sub.get_discrete_state(0).CopyToVector()
    sub.SetDiscreteState(0, saved + 1.0 + np.arange(saved.size))
    idx = np.nonzero(lin.discrete_state(ctx) != before)[0]
    sub.SetDiscreteState(0, saved)
    return idx


def loop_with_one_period_latency(scenario):
    """(the smooth twin with its command one control period late, held at the home
    posture; its left-out effects)."""
    smooth, left = smooth_part(scenario)
    h = smooth.hardware.control_period
    smooth = dataclasses.replace(smooth, hardware=dataclasses.replace(
        smooth.hardware, command_latency_s=h))
    home = scenario.arm_description.home
    loop = build_closed_loop(smooth, trajectory=SmoothJointTrajectory.constant(home), log=False)
    return loop, left


def split_at_command(J, hold):
    """(F, G, H) of the loop's Jacobian J with its command one period late, cut at the
    hold b: x' = F x + G b, b' = H x (the command depends on the state only)."""
    rest = np.setdiff1d(np.arange(J.shape[0]), hold)
    if np.max(np.abs(J[np.ix_(hold, hold)])) > 1e-12:
        raise ValueError("the command hold feeds itself; the loop cannot be cut there")
    return J[np.ix_(rest, rest)], J[np.ix_(rest, hold)], J[np.ix_(hold, rest)]


def linearize_twin(scenario):
    """Drake's linearisation of the twin's discrete-time loop holding the home posture,
    as `run` simulates it but for the left-out effects (LEFT_OUT): its command cut at a
    one-period hold, x' = F x + G b, b' = H x, so that any command latency of m periods
    is the lifted map of analysis.sampled.lifted_delay_loop. Reports the loop's
    spectral radius at its configured latency and the largest command latency it
    keeps stable (frequency sweeping, analysis.sampled.largest_stable_delay_of)."""
    loop, left = loop_with_one_period_latency(scenario)
    ctx = loop.diagram.CreateDefaultContext()
    home = scenario.arm_description.home
    ctx, residual = discrete_equilibrium(loop, ctx, home)
    J = lin.discrete_update_jacobian(loop.diagram, ctx)
    F, G, H = split_at_command(J, _hold_indices(loop, ctx))
    hw = scenario.hardware
    h = hw.control_period
    m_cfg = int(round(hw.command_latency_s / h))
    radius = sampled.spectral_radius(sampled.lifted_delay_loop(F, G, H, m_cfg))
    m_max, rho_max, rho_next, theta = sampled.largest_stable_delay_of(F, G, H)
    q_eq = lin.discrete_state(ctx)[:loop.n]
    age = hw.latency_samples()[0]
    finite = m_max is not None and np.isfinite(m_max)
    every = m_max is not None and not finite
    return dict(
        model="the twin's loop as run simulates it (discrete plant, hold, latency, "
              "sensors, filter, actuator lag, friction), linearised by Drake at the held "
              "home posture",
        method=f"AutoDiffXd Jacobian of Drake's discrete update ({J.shape[0]} states with "
               "a one-period command hold), lifted to each command latency",
        left_out=left, equilibrium_residual=residual,
        equilibrium_offset_rad=float(np.max(np.abs(q_eq - home))),
        states=int(F.shape[0] + m_cfg * G.shape[1]), spectral_radius=radius,
        stable=radius < 1.0, slowest_rate_per_s=float(np.log(radius) / h),
        command_latency_s=m_cfg * h, measurement_age_s=age,
        largest_stable_command_latency_s=m_max * h if finite else None,
        largest_stable_command_latency_periods=m_max if finite else None,
        stable_at_every_latency=every,
        spectral_radius_there=rho_max, spectral_radius_one_period_beyond=rho_next,
        crossing_frequency_rad_s=None if theta is None else float(theta / h))


def delay_section(game, solution, hardware):
    """The nominal error system's exact discretisation (no actuator lag, filter,
    friction or model error): its largest stable loop delay against the loop's."""
    h = hardware.control_period
    K, B = sum(solution.K), game.B[0]
    age, command = hardware.latency_samples()
    delay = int(round((age + command) / h))
    Phi, Gamma = sampled.zoh_discretisation(game.A, B, h)
    m_max, rho_max, rho_next, _ = sampled.largest_stable_delay_of(Phi, Gamma, -K)
    return dict(model="the nominal error system (spec eqs. (10)-(12)) sampled with a "
                      "zero-order hold and a pure loop delay: no actuator lag, filter, "
                      "friction or model error",
                control_period_s=h, loop_delay_s=delay * h, loop_delay_periods=delay,
                predicted_spectral_radius=sampled.delayed_spectral_radius(game.A, B, K, h, delay),
                largest_stable_delay_s=None if m_max is None else m_max * h,
                largest_stable_delay_periods=m_max, spectral_radius_there=rho_max,
                spectral_radius_one_period_beyond=rho_next)


def twin_section(scenario, game, solution, check_duration_s=None, progress=None):
    """The report's twin part: the delay margin of the twin's loop (Drake's
    linearisation) or why Drake cannot linearise it, optionally checked by simulating
    check_duration_s at 0.9 and 1.1 times it, and the nominal error system's margin."""
    say = progress or (lambda text: None)
    hw = scenario.hardware
    out = {}
    reason = why_not(scenario)
    if reason:
        out["drake"] = dict(applies=False, reason=reason)
    else:
        say("linearising the twin's discrete-time loop (Drake, AutoDiffXd)")
        rigid = scenario.world.rigid_counterpart(scenario)
        out["drake"] = dict(applies=True, **linearize_twin(rigid))
        if rigid is not scenario:
            out["drake"]["world"] = ("the welded world: the arm carrying its gripper as one "
                                     "rigid body, the free block left out")
        margin = out["drake"]["largest_stable_command_latency_s"]
        if check_duration_s and margin:
            say(f"simulating the twin's task and {check_duration_s:g} s of holding at 0.9 "
                "and 1.1 times its delay margin")
            out["drake"]["simulated_check"] = check_margin(rigid, margin, check_duration_s)
    if hw.control_period:
        out["error_system_delay"] = delay_section(game, solution, hw)
    return out
