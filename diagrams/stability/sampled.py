"""Stability of the twin's sampled, delayed loop: Drake's linearisation of the discrete-time
loop against the exact discretisation of the error system (analysis.sampled).

Drake linearises a discrete-time loop only when it is single-rate (one periodic update
for every discrete state) and differentiable: the plant discrete at the control period,
the sensors at it or off. Encoders (quantisation has no derivative), position noise
(random) and backlash (not differentiable at the play's edges) are left out of the
linearised loop, and the report says so. Drake's `Linearize` itself takes only a
difference-equation system with one discrete state group; a loop with holds, delays or
sensors has several, so their update is differentiated in AutoDiffXd instead
(analysis.linearization.discrete_update_jacobian): the same map the Simulator steps.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import Linearize

from baxter_nash import models
from baxter_nash.analysis import linearization as lin
from baxter_nash.analysis import sampled
from baxter_nash.systems import SmoothJointTrajectory

from baxter_nash.diagrams.loop.closed_loop import build_closed_loop

LEFT_OUT = (("encoder_ticks", 0, "encoders (quantisation has no derivative)"),
            ("position_noise_rad", 0.0, "position noise (random)"),
            ("backlash_rad", [], "backlash (not differentiable at the play's edges)"))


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


def _jacobian(loop, ctx):
    if ctx.num_discrete_state_groups() == 1:
        lin_sys = Linearize(loop.diagram, ctx, InputPortSelection.kNoInput,
                            OutputPortSelection.kNoOutput, equilibrium_check_tolerance=1e-6)
        return lin_sys.A(), "Drake's Linearize (one discrete state group)"
    return lin.discrete_update_jacobian(loop.diagram, ctx), (
        f"AutoDiffXd Jacobian of Drake's discrete update ({ctx.num_discrete_state_groups()} "
        "discrete state groups, which Linearize refuses)")


def linearize_twin(scenario):
    """Drake's linearisation of the twin's discrete-time loop holding the home posture."""
    smooth, left = smooth_part(scenario)
    loop = build_closed_loop(smooth, trajectory=SmoothJointTrajectory.constant(models.ARM.home),
                             log=False)
    ctx = loop.diagram.CreateDefaultContext()
    ctx, residual = discrete_equilibrium(loop, ctx, models.ARM.home)
    J, method = _jacobian(loop, ctx)
    w = np.linalg.eigvals(J)
    radius = float(np.max(np.abs(w)))
    q_eq = lin.discrete_state(ctx)[:loop.n]
    return dict(method=method, left_out=left, equilibrium_residual=residual,
                equilibrium_offset_rad=float(np.max(np.abs(q_eq - models.ARM.home))),
                states=int(J.shape[0]), spectral_radius=radius, stable=radius < 1.0,
                slowest_rate_per_s=float(np.log(radius) / smooth.hardware.control_period))


def delay_section(game, solution, hardware):
    """The sampled error system's largest stable delay against the loop's delay."""
    h = hardware.control_period
    K, B = sum(solution.K), game.B[0]
    age, command = hardware.latency_samples()
    delay = int(round((age + command) / h))
    m_max, rho_max, rho_next = sampled.largest_stable_delay(game.A, B, K, h)
    return dict(control_period_s=h, loop_delay_s=delay * h, loop_delay_periods=delay,
                predicted_spectral_radius=sampled.delayed_spectral_radius(game.A, B, K, h, delay),
                largest_stable_delay_s=None if m_max is None else m_max * h,
                largest_stable_delay_periods=m_max, spectral_radius_there=rho_max,
                spectral_radius_one_period_beyond=rho_next)


def twin_section(scenario, game, solution):
    """The report's twin part: the delay margin, and Drake's linearisation or why not."""
    hw = scenario.hardware
    out = {}
    if hw.control_period:
        out["delay"] = delay_section(game, solution, hw)
    reason = why_not(scenario)
    out["drake"] = dict(applies=False, reason=reason) if reason else \
        dict(applies=True, **linearize_twin(scenario))
    return out
