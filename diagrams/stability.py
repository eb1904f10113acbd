"""The stability report: Drake's linearisations of the closed loop against the analytic A_cl.

Checks (all with Drake's tools on the real diagram):
- Linearize at an equilibrium (constant desired posture, zero velocity and error):
  the plant's 14 states mapped to error coordinates give A_cl = A - sum_i B_i K_i;
- FirstOrderTaylorApproximation at instants of the pick-and-place (not equilibria):
  the error dynamics' Jacobian is A_cl there too, with the exact model;
- RealContinuousLyapunovEquation: X > 0 with A_cl' X + X A_cl = -I, and V = e' X e
  decreasing along the simulated run (and e' P_i e where Q_i + sum_j K_j' R_ij K_j > 0);
- margins: the true arm heavier than the controller's model (masses and inertias
  scaled), and an unmodelled payload at the gripper, found by bisection.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
from scipy.optimize import least_squares

import models
from analysis import stability as st
from systems import SmoothJointTrajectory

from .config import ModelConfig
from .pick_and_place import build_pick_and_place, solve_game


NOISE_RAD = 1e-6
SAG_RAD = 0.05    # a held posture this far off q_des is the paper's whole initial error


def equilibrium_loop(config, game_solution, q_des=None, q_guess=None):
    """The closed loop holding q_des, at its equilibrium (found when the model is wrong).

    q_guess: where to look first (a neighbouring equilibrium when following a branch).
    Returns (diagram, context, handles, x_eq) or raises RuntimeError when no
    equilibrium is found.
    """
    q_des = models.HOME_Q if q_des is None else np.asarray(q_des, dtype=float)
    traj = SmoothJointTrajectory.constant(q_des)
    diagram, h = build_pick_and_place(config, trajectory=traj, game_solution=game_solution,
                                      log=False, with_cost=False)
    ctx = diagram.CreateDefaultContext()
    plant_ctx = h.plant.GetMyMutableContextFromRoot(ctx)
    n = h.plant.num_velocities()

    def vdot(q):
        h.plant.SetPositionsAndVelocities(plant_ctx, np.concatenate([q, np.zeros(n)]))
        return h.plant.EvalTimeDerivatives(plant_ctx).CopyToVector()[n:]

    x = np.concatenate([q_des, np.zeros(n)])
    if config.plant != config.controller:
        lim = models.arm_limits(h.plant, h.arm)
        best = None
        # Following a branch, look only near the neighbouring equilibrium (no jumps).
        starts = [np.asarray(q_guess, dtype=float)] if q_guess is not None else \
            [q_des, 0.5 * (lim["lower"] + lim["upper"])]
        for start in starts:
            sol = least_squares(vdot, start, xtol=1e-15, ftol=1e-15, gtol=1e-15)
            if best is None or np.max(np.abs(sol.fun)) < np.max(np.abs(best.fun)):
                best = sol
            if np.max(np.abs(sol.fun)) <= 1e-9:
                break
        if np.max(np.abs(best.fun)) > 1e-9:
            raise RuntimeError(f"no equilibrium found (residual {np.max(np.abs(best.fun)):.3g})")
        outside = (best.x < lim["lower"]) | (best.x > lim["upper"])
        if np.any(outside):
            k = int(np.argmax(outside))
            raise RuntimeError(f"the equilibrium is outside the joint limits (joint "
                               f"{models.SHORT_NAMES[k]} at {best.x[k]:.3f} rad)")
        x[:n] = best.x
    h.plant.SetPositionsAndVelocities(plant_ctx, x)
    return diagram, ctx, h, x


def linearized_loop(config, game_solution, q_des=None, q_guess=None):
    """(A_e, verdict, x_eq) of Drake's Linearize of the closed loop at its equilibrium."""
    diagram, ctx, h, x = equilibrium_loop(config, game_solution, q_des, q_guess)
    idx = st.state_indices(diagram, ctx, h.plant)
    A_e, _ = st.linearize_error_dynamics(diagram, ctx, idx, config.alpha * np.eye(7))
    return A_e, st.verdict(A_e), x


def _interpolated(config, t):
    """The config with its model errors scaled by t (0: exact model, 1: as configured)."""
    def mix(m):
        return ModelConfig(mass_scale=1.0 + t * (m.mass_scale - 1.0), payload_kg=t * m.payload_kg)
    return dataclasses.replace(config, horizon="infinite", plant=mix(config.plant),
                               controller=mix(config.controller))


def _with_plant(config, **changes):
    return dataclasses.replace(config, plant=dataclasses.replace(config.plant, **changes))


def _stable(config, game_solution, q_guess=None):
    """(stable, q_eq): Drake's verdict at the equilibrium found near q_guess."""
    try:
        _, v, x = linearized_loop(config, game_solution, q_guess=q_guess)
        return v.stable, x[:7]
    except RuntimeError:
        return False, None


def _branch_point(make, gs, nominal, value, A_cl):
    """Drake's linearisation at `value`, on the equilibrium branch followed from nominal."""
    def found(v, guess):
        try:
            return True, equilibrium_loop(make(v), gs, q_guess=guess)[3][:7]
        except RuntimeError:
            return False, None
    spacing = "linear" if nominal == 0.0 else "geometric"
    reached, bracketed, q = st.follow_branch(found, nominal, value, spacing=spacing, steps=8)
    if bracketed:
        return dict(stable=False, note=f"the branch ends at {reached:.4g}: "
                                       + _failure_reason(make(value), gs, q))
    A_m, v_m, x_m = linearized_loop(make(float(value)), gs, q_guess=q)
    return dict(stable=v_m.stable, spectral_abscissa=v_m.spectral_abscissa,
                eigenvalue_shift=st.eigenvalue_distance(A_m, A_cl),
                equilibrium_offset_rad=float(np.max(np.abs(x_m[:7] - models.HOME_Q))))


def _failure_reason(config, gs, q_guess):
    try:
        return linearized_loop(config, gs, q_guess=q_guess)[1].text()
    except RuntimeError as exc:
        return str(exc)


def _margin(exact, gs, make, lo, hi, spacing, max_sag=None):
    """follow_branch on Drake's verdict; with max_sag, the held posture must also stay
    within max_sag rad of q_des."""
    def evaluate(value, guess):
        ok, q = _stable(make(value), gs, guess)
        if ok and max_sag is not None:
            ok = float(np.max(np.abs(q - models.HOME_Q))) <= max_sag
        return ok, q
    return st.follow_branch(evaluate, lo, hi, spacing=spacing)


def stability_report(config, instants=(1.0, 4.0, 8.0, 12.0, 16.0, 19.0), margins=True,
                     mass_bounds=(1.0, 64.0), min_mass_scale=1.0 / 64.0,
                     payload_bounds=(0.0, 200.0), samples=None):
    """Every check of the module docstring, as a JSON-ready dict (see README)."""
    from .simulate import simulate

    config.validate()
    game, sol = solve_game(dataclasses.replace(config, horizon="infinite"))
    gs = (game, sol)
    exact = dataclasses.replace(config, horizon="infinite", plant=ModelConfig(),
                                controller=ModelConfig())
    A_cl = sol.A_cl
    report = {"schema": "baxter-nash/stability/1", "config": config.as_dict()}

    A_e, v_eq, _ = linearized_loop(exact, gs)
    report["equilibrium"] = dict(
        posture=models.HOME_Q.tolist(),
        eigenvalues_drake=[[z.real, z.imag] for z in st.sorted_eigenvalues(A_e)],
        eigenvalues_analytic=[[z.real, z.imag] for z in st.sorted_eigenvalues(A_cl)],
        eigenvalue_distance=st.eigenvalue_distance(A_e, A_cl),
        matrix_difference=float(np.max(np.abs(A_e - A_cl))),
        verdict=v_eq.text(), stable=v_eq.stable, spectral_abscissa=v_eq.spectral_abscissa)

    run = simulate(dataclasses.replace(exact, duration=max(max(instants) + 1.0, 20.0)))
    diagram, h = build_pick_and_place(exact, game_solution=gs, log=False, with_cost=False)
    ctx = diagram.CreateDefaultContext()
    idx = st.state_indices(diagram, ctx, h.plant)
    taylor = []
    for t in instants:
        k = int(np.argmin(np.abs(run.t - t)))
        ctx.SetTime(float(run.t[k]))
        h.plant.SetPositionsAndVelocities(h.plant.GetMyMutableContextFromRoot(ctx),
                                          np.concatenate([run.q[k], run.v[k]]))
        A_t = st.taylor_error_dynamics(diagram, ctx, idx, exact.alpha * np.eye(7))
        taylor.append(dict(t=float(run.t[k]), matrix_difference=float(np.max(np.abs(A_t - A_cl))),
                           eigenvalue_distance=st.eigenvalue_distance(A_t, A_cl)))
    report["trajectory_taylor"] = taylor

    X, xmin = st.lyapunov_certificate(A_cl)
    E = run.e
    V = np.einsum("ti,ij,tj->t", E, X, E)
    # Within integrator tolerance: once |e| is below NOISE_RAD (the accuracy to which the
    # simulated error matches the linear prediction), V is integrator noise.
    floor = float(np.linalg.eigvalsh(X)[-1]) * NOISE_RAD**2
    dec, inc, count = st.decrease_check(V, floor)
    players = []
    for i, P in enumerate(sol.P):
        W = game.Q[i] + sum(sol.K[j].T @ game.R[i][j] @ sol.K[j] for j in range(game.N))
        wmin = float(np.linalg.eigvalsh(0.5 * (W + W.T))[0])
        Vi = np.einsum("ti,ij,tj->t", E, P, E)
        d_i, inc_i, _ = st.decrease_check(Vi, float(np.max(np.abs(np.linalg.eigvalsh(P))))
                                          * NOISE_RAD**2)
        players.append(dict(player=i + 1, W_min_eigenvalue=wmin, theory_says_decreasing=wmin > 0,
                            decreasing=d_i, largest_increase=inc_i))
    report["lyapunov"] = dict(X_min_eigenvalue=xmin, X_positive_definite=xmin > 0,
                              V_decreasing=dec, largest_increase=inc, samples_checked=count,
                              floor=floor, players=players)

    if config.plant != config.controller:
        try:
            A_m, v_m, x_m = linearized_loop(dataclasses.replace(config, horizon="infinite"), gs)
            report["configured_model_error"] = dict(
                verdict=v_m.text(), stable=v_m.stable,
                spectral_abscissa=v_m.spectral_abscissa,
                equilibrium_offset_rad=float(np.max(np.abs(x_m[:7] - models.HOME_Q))),
                offending=[[z.real, z.imag] for z in v_m.offending])
        except RuntimeError as exc:
            report["configured_model_error"] = dict(verdict=f"UNSTABLE: {exc}", stable=False)
        report["configured_model_error"]["holding_branch"] = _branch_point(
            lambda t: _interpolated(config, t), gs, 0.0, 1.0, A_cl)

    if margins:
        samples = samples or dict(mass_scale=[0.5, 1.05, 1.5, 2.0], payload_kg=[0.5, 1.0, 2.0])
        nominal = dict(mass_scale=1.0, payload_kg=0.0)
        moves = []
        for key, values in samples.items():
            for val in values:
                make = lambda v, key=key: _with_plant(exact, **{key: v})
                moves.append(dict(error=key, value=val,
                                  **_branch_point(make, gs, nominal[key], val, A_cl)))
        m_max, m_br, q_m = _margin(exact, gs, lambda v: _with_plant(exact, mass_scale=v),
                                   *mass_bounds, "geometric")
        inv_max, inv_br, _ = _margin(exact, gs,
                                     lambda r: _with_plant(exact, mass_scale=1.0 / r),
                                     1.0, 1.0 / min_mass_scale, "geometric")
        p_max, p_br, q_p = _margin(exact, gs, lambda m: _with_plant(exact, payload_kg=m),
                                   *payload_bounds, "linear")
        sag = SAG_RAD
        m_sag = _margin(exact, gs, lambda v: _with_plant(exact, mass_scale=v),
                        *mass_bounds, "geometric", max_sag=sag)[0]
        p_sag = _margin(exact, gs, lambda m: _with_plant(exact, payload_kg=m),
                        *payload_bounds, "linear", max_sag=sag)[0]
        limits = {}
        for name, make, value, bracketed, q in (
                ("mass_scale_max", lambda v: _with_plant(exact, mass_scale=v), m_max, m_br, q_m),
                ("payload_kg_max", lambda v: _with_plant(exact, payload_kg=v), p_max, p_br, q_p)):
            if bracketed:
                limits[name] = _failure_reason(make(value * 1.01 + 1e-3), gs, q)
        report["margins"] = dict(
            eigenvalue_moves=moves,
            mass_scale_max=m_max, mass_scale_bracketed=m_br,
            mass_scale_max_sag_rad=float(np.max(np.abs(q_m - models.HOME_Q))),
            mass_scale_min=1.0 / inv_max, mass_scale_min_bracketed=inv_br,
            payload_kg_max=p_max, payload_bracketed=p_br,
            payload_max_sag_rad=float(np.max(np.abs(q_p - models.HOME_Q))),
            limited_by=limits,
            sag_limit_rad=sag, mass_scale_max_within_sag=m_sag,
            payload_kg_max_within_sag=p_sag,
            note="largest true/model mass-and-inertia ratio, and largest unmodelled "
                 "gripper payload, for which Drake's linearisation at the holding "
                 "equilibrium stays stable; the equilibrium is followed from the exact "
                 "model (continuation, then bisection; 'bracketed' false: stable up to "
                 "the bound); *_sag_rad: how far that equilibrium is from q_des")
    return report


def format_report(r):
    """A plain-text table of a stability report."""
    eq = r["equilibrium"]
    lines = ["Closed-loop stability (Drake Linearize vs analytic A_cl = A - sum B_i K_i)",
             f"  verdict at the equilibrium: {eq['verdict']}",
             f"  eigenvalue distance {eq['eigenvalue_distance']:.2e}, "
             f"matrix difference {eq['matrix_difference']:.2e}",
             f"  {'#':>3} {'Drake':>26} {'analytic':>26}"]
    for k, (a, b) in enumerate(zip(eq["eigenvalues_drake"], eq["eigenvalues_analytic"])):
        lines.append(f"  {k:>3} {a[0]:>12.6f}{a[1]:+12.6f}j {b[0]:>12.6f}{b[1]:+12.6f}j")
    lines.append("  Along the pick-and-place (FirstOrderTaylorApproximation):")
    for row in r["trajectory_taylor"]:
        lines.append(f"    t = {row['t']:6.2f} s: |A_taylor - A_cl| = {row['matrix_difference']:.2e}")
    ly = r["lyapunov"]
    lines.append(f"  Lyapunov X (A_cl'X + XA_cl = -I): smallest eigenvalue {ly['X_min_eigenvalue']:.4g}; "
                 f"V = e'Xe decreasing over {ly['samples_checked']} samples: {ly['V_decreasing']}")
    for p in ly["players"]:
        lines.append(f"    e'P{p['player']}e: min eig(Q_i + sum K'RK) = {p['W_min_eigenvalue']:.4g}, "
                     f"theory says decreasing: {p['theory_says_decreasing']}, "
                     f"observed decreasing: {p['decreasing']}")
    if "configured_model_error" in r:
        c = r["configured_model_error"]
        lines.append(f"  With the configured model error, at the equilibrium found from q_des: "
                     f"{c['verdict']}")
        b = c["holding_branch"]
        lines.append("    on the holding branch followed from the exact model: "
                     + (b["note"] if "note" in b else
                        f"stable: {b['stable']}, spectral abscissa {b['spectral_abscissa']:.4f}, "
                        f"held posture {b['equilibrium_offset_rad']:.3f} rad off"))
    if "margins" in r:
        m = r["margins"]
        lines.append("  Model errors (true arm vs controller's model):")
        for mv in m["eigenvalue_moves"]:
            if "spectral_abscissa" in mv:
                lines.append(f"    {mv['error']} = {mv['value']}: spectral abscissa "
                             f"{mv['spectral_abscissa']:.4f}, eigenvalues move by up to "
                             f"{mv['eigenvalue_shift']:.3f}, stable: {mv['stable']}")
            else:
                lines.append(f"    {mv['error']} = {mv['value']}: {mv['note']}")
        lines.append(f"    largest mass/inertia scale kept stable: {m['mass_scale_max']:.3f}"
                     + ("" if m["mass_scale_bracketed"] else " (stable up to the search bound)")
                     + f", the held posture then {m['mass_scale_max_sag_rad']:.3f} rad off")
        lines.append(f"    smallest mass/inertia scale kept stable: {m['mass_scale_min']:.4f}"
                     + ("" if m["mass_scale_min_bracketed"] else " (stable down to the search bound)"))
        lines.append(f"    largest gripper payload kept stable: {m['payload_kg_max']:.3f} kg"
                     + ("" if m["payload_bracketed"] else " (stable up to the search bound)")
                     + f", the held posture then {m['payload_max_sag_rad']:.3f} rad off")
        for name, why in m["limited_by"].items():
            lines.append(f"    just beyond {name}: {why}")
        lines.append(f"    keeping the held posture within {m['sag_limit_rad']} rad: mass/inertia "
                     f"scale up to {m['mass_scale_max_within_sag']:.4f}, payload up to "
                     f"{m['payload_kg_max_within_sag']:.4f} kg")
    return "\n".join(lines)


def write_report(report, path):
    with open(path, "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
