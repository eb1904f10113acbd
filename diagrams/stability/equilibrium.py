"""The closed loop holding a posture: its equilibrium, Drake's linearisation there, and
that equilibrium followed as a model error grows (no jumps between branches).

With the exact model the loop holds q_des exactly; when the simulated arm differs from
the controller's model it settles elsewhere (it sags), and that equilibrium is found by
least squares on the plant's accelerations.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import least_squares

from baxter_nash.analysis import continuation, linearization as lin
from baxter_nash.systems import SmoothJointTrajectory

from baxter_nash.diagrams.loop.closed_loop import build_closed_loop
from baxter_nash.diagrams.controllers import Nash
from baxter_nash.diagrams.arm import ArmDeviation
from baxter_nash.diagrams.scenario import as_welded

RESIDUAL_TOL = 1e-9
EQUILIBRIUM_TOL = 1e-6     # as Drake's Linearize checks it


class NoEquilibrium(RuntimeError):
    """No equilibrium near the guess, or one outside the joint limits (the message says)."""


def _inert_states(loop, ctx):
    """The continuous states that feed nothing (lin.feeding_states), e.g. the integral of
    Drake's InverseDynamicsController with ki = 0: they drift at a sagged posture, never
    settle, and take no part in the equilibrium or its stability."""
    A = lin.taylor_all(loop.diagram, ctx)
    return np.setdiff1d(np.arange(A.shape[0]), lin.feeding_states(A))


def _unknowns(loop, ctx):
    """(plant state indices, the controller's continuous states that feed the loop)."""
    idx = lin.state_indices(loop.diagram, ctx, loop.plant)
    size = ctx.num_continuous_states()
    return idx, np.setdiff1d(np.arange(size), np.concatenate([idx, _inert_states(loop, ctx)]))


def _rest_residual(loop, ctx):
    """(residual(u), unknowns at ctx): at rest (v = 0) the loop's derivatives but q' and
    the inert states' as a function of u = [q; the controller's other continuous states
    (integrators)]."""
    n = loop.n
    idx, others = _unknowns(loop, ctx)
    size = ctx.num_continuous_states()
    q_idx, v_idx = idx[:n], idx[n:]
    keep = np.concatenate([v_idx, others])

    def residual(u):
        x = np.zeros(size)
        x[q_idx], x[others] = u[:n], u[n:]
        ctx.SetContinuousState(x)        # (not a held mutable vector: that skips Drake's
        return loop.diagram.EvalTimeDerivatives(ctx).CopyToVector()[keep]   # cache reset)
    start = ctx.get_continuous_state_vector().CopyToVector()
    return residual, np.concatenate([start[q_idx], start[others]]), (q_idx, others)


def _solve_equilibrium(loop, ctx, q_des, q_guess):
    """The rest posture (and controller states) where every derivative vanishes."""
    residual, u0, (q_idx, others) = _rest_residual(loop, ctx)
    n = loop.n
    lim = loop.limits
    starts = [np.asarray(q_guess, dtype=float)] if q_guess is not None else \
        [q_des, 0.5 * (lim["lower"] + lim["upper"])]
    best = None
    for start in starts:
        u = np.concatenate([start[:n], np.asarray(start[n:]) if len(start) > n else u0[n:]])
        sol = least_squares(residual, u, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if best is None or np.max(np.abs(sol.fun)) < np.max(np.abs(best.fun)):
            best = sol
        if np.max(np.abs(sol.fun)) <= RESIDUAL_TOL:
            break
    if np.max(np.abs(best.fun)) > RESIDUAL_TOL:
        raise NoEquilibrium(f"no equilibrium found (residual {np.max(np.abs(best.fun)):.3g})")
    q = best.x[:n]
    outside = (q < lim["lower"]) | (q > lim["upper"])
    if np.any(outside):
        k = int(np.argmax(outside))
        raise NoEquilibrium(f"the equilibrium is outside the joint limits (joint "
                            f"{loop.scenario.arm_description.short_names[k]} at "
                            f"{q[k]:.3f} rad)")
    residual(best.x)          # leave the context at the equilibrium
    return best.x


def equilibrium_loop(scenario, q_des=None, q_guess=None):
    """The closed loop holding q_des (default: the home posture), at its equilibrium.

    q_guess: where to look first (a neighbouring equilibrium when following a branch:
    the posture, then the controller's states). Returns (loop, context, u_eq) with
    u_eq = [q; controller states]; raises NoEquilibrium.
    """
    q_des = scenario.arm_description.home if q_des is None else np.asarray(q_des, dtype=float)
    loop = build_closed_loop(scenario, trajectory=SmoothJointTrajectory.constant(q_des),
                             log=False)
    ctx = loop.diagram.CreateDefaultContext()
    loop.plant.SetPositionsAndVelocities(loop.plant.GetMyMutableContextFromRoot(ctx),
                                         np.concatenate([q_des, np.zeros(loop.n)]))
    if scenario.exact_model:
        return loop, ctx, np.concatenate([q_des, np.zeros(_unknowns(loop, ctx)[1].size)])
    return loop, ctx, _solve_equilibrium(loop, ctx, q_des, q_guess)


def linearized_loop(scenario, q_des=None, q_guess=None):
    """(A, verdict, u_eq): Drake's Linearize of the loop at its equilibrium, for the
    paper's Nash law in the error coordinates of eqs. (2)-(3); for any other controller
    Drake's FirstOrderTaylorApproximation there, over the continuous states that feed the
    dynamics (lin.feeding_states: an integral with zero gain, as in Drake's
    InverseDynamicsController with ki = 0, feeds nothing, drifts at a sagged posture and
    is left out), with the equilibrium checked on those states; the verdict needs only
    the eigenvalues."""
    loop, ctx, u = equilibrium_loop(scenario, q_des, q_guess)
    if isinstance(scenario.controller, Nash) and ctx.num_continuous_states() == 2 * loop.n:
        idx = lin.state_indices(loop.diagram, ctx, loop.plant)
        A, _ = lin.linearize_error_dynamics(loop.diagram, ctx, idx,
                                            scenario.controller.alpha * np.eye(loop.n))
    else:
        A = lin.taylor_all(loop.diagram, ctx)
        keep = lin.feeding_states(A)
        drift = np.max(np.abs(loop.diagram.EvalTimeDerivatives(ctx).CopyToVector()[keep]))
        if drift > EQUILIBRIUM_TOL:
            raise NoEquilibrium(f"not at an equilibrium (derivatives up to {drift:.3g})")
        A = A[np.ix_(keep, keep)]
    return A, lin.verdict(A), u


def interpolated(scenario, t):
    """The scenario with its model errors scaled by t (0: exact model, 1: as configured)."""
    def mix(m):
        return dataclasses.replace(m, mass_scale=1.0 + t * (m.mass_scale - 1.0),
                                   payload_kg=t * m.payload_kg,
                                   link_perturbation=t * m.link_perturbation,
                                   damping_scale=1.0 + t * (m.damping_scale - 1.0))
    return dataclasses.replace(scenario, plant=mix(scenario.plant),
                               controller_model=mix(scenario.controller_model))


def with_plant(scenario, **changes):
    return dataclasses.replace(scenario, plant=dataclasses.replace(scenario.plant, **changes))


def offset_from_home(u, arm):
    """How far the held posture (the first n entries of u) is from `arm`'s home posture."""
    return float(np.max(np.abs(np.asarray(u)[:arm.n_joints] - arm.home)))


def stable_at(scenario, q_guess=None):
    """(stable, u_eq): Drake's verdict at the equilibrium found near q_guess."""
    try:
        _, v, u = linearized_loop(scenario, q_guess=q_guess)
        return v.stable, u
    except NoEquilibrium:
        return False, None


def just_beyond(value):
    """A model error a little past the end of a branch, where its failure is described."""
    return value * 1.01 + 1e-3


def failure_reason(scenario, q_guess):
    try:
        return linearized_loop(scenario, q_guess=q_guess)[1].text()
    except NoEquilibrium as exc:
        return str(exc)


BRANCH_STEP_RAD = 0.3      # rad; the held posture moves at most this much in one accepted step


def _no_jumps(arm):
    """follow_branch's settings: a step may move the held posture at most BRANCH_STEP_RAD."""
    n = arm.n_joints

    def posture_move(old, new):
        return float(np.max(np.abs(np.asarray(new)[:n] - np.asarray(old)[:n])))
    return dict(distance=posture_move, max_move=BRANCH_STEP_RAD)


def branch_point(make, nominal, value, A_cl, name="the model error"):
    """Drake's linearisation at `value`, on the equilibrium branch followed from nominal.

    make(v): the scenario at model error v (`name` says what v is). Returns a dict:
    stable, spectral_abscissa, eigenvalue_shift (from A_cl), equilibrium_offset_rad; or
    stable False, lost_at (the v where the holding equilibrium is lost) and a note.
    """
    def found(v, guess):
        try:
            return True, equilibrium_loop(make(v), q_guess=guess)[2]
        except NoEquilibrium:
            return False, None
    spacing = "linear" if nominal == 0.0 else "geometric"
    arm = make(nominal).arm_description
    reached, bracketed, q = continuation.follow_branch(found, nominal, value, spacing=spacing,
                                                       steps=8, **_no_jumps(arm))
    if bracketed:
        return dict(stable=False, lost_at=float(reached),
                    note=f"the holding equilibrium followed from the exact model is lost at "
                         f"{name} = {reached:.4g}: "
                         + failure_reason(make(just_beyond(reached)), q))
    A_m, v_m, u_m = linearized_loop(make(float(value)), q_guess=q)
    return dict(stable=v_m.stable, spectral_abscissa=v_m.spectral_abscissa,
                eigenvalue_shift=lin.eigenvalue_distance(A_m, A_cl),
                equilibrium_offset_rad=offset_from_home(u_m, arm))


def margin(make, lo, hi, spacing, max_sag=None):
    """follow_branch on Drake's verdict; with max_sag, the held posture must also stay
    within max_sag rad of q_des. Returns (value, bracketed, q_eq)."""
    arm = make(lo).arm_description

    def evaluate(value, guess):
        ok, q = stable_at(make(value), guess)
        if ok and max_sag is not None:
            ok = offset_from_home(q, arm) <= max_sag
        return ok, q
    if not evaluate(lo, None)[0]:
        return lo, True, None          # not even the exact model: no margin at all
    return continuation.follow_branch(evaluate, lo, hi, spacing=spacing, **_no_jumps(arm))


SAG_RAD = 0.05    # a held posture this far off q_des is the paper's whole initial error
MASS_BOUNDS = (1.0, 64.0)           # true/model mass-and-inertia ratio searched
PAYLOAD_BOUNDS = (0.0, 200.0)       # unmodelled gripper payload searched (kg)


def exact_counterpart(scenario):
    """The scenario's loop on the ideal, exactly modelled, continuous arm (as_welded;
    the arm carries the gripper as one body if the scenario's world is the contact
    world): where the model-error margins start."""
    welded = as_welded(scenario)
    exact = ArmDeviation(with_gripper=welded.controller_model.with_gripper)
    return dataclasses.replace(welded, plant=exact, controller_model=exact)


def model_error_margins(exact, max_sag=None):
    """{"mass_scale": (value, bracketed, q_eq), "payload_kg": (...)}: `margin` of the
    true arm's mass scale and of an unmodelled payload, from the exact model up to the
    search bounds (bracketed False: stable, or within max_sag, up to the bound)."""
    mass = lambda v: with_plant(exact, mass_scale=v)        # noqa: E731
    payload = lambda m: with_plant(exact, payload_kg=m)     # noqa: E731
    return {"mass_scale": margin(mass, *MASS_BOUNDS, "geometric", max_sag),
            "payload_kg": margin(payload, *PAYLOAD_BOUNDS, "linear", max_sag)}
