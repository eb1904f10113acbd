"""The stability report: Drake's linearisations of the closed loop against the design's A_cl.

Checks (all with Drake's tools on the real diagram):
- Linearize at an equilibrium (constant desired posture, zero velocity and error):
  the plant's states mapped to error coordinates give A_cl = A - sum_i B_i K_i;
- FirstOrderTaylorApproximation at instants of the pick-and-place (not equilibria):
  the error dynamics' Jacobian is A_cl there too, with the exact model;
- RealContinuousLyapunovEquation: X > 0 with A_cl' X + X A_cl = -I, and V = e' X e
  decreasing along the simulated run (and e' P_i e where Q_i + sum_j K_j' R_ij K_j > 0);
- margins: the true arm heavier or lighter than the controller's model (masses and
  inertias scaled), and an unmodelled payload at the gripper, followed from the exact
  model by continuation (diagrams.stability.equilibrium).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from baxter_nash.analysis import linearization as lin

from baxter_nash.diagrams.stability import equilibrium as eq
from baxter_nash.diagrams.controllers import Nash
from baxter_nash.diagrams.scenario import as_welded
from baxter_nash.diagrams.stability.sampled import twin_section
from baxter_nash.diagrams.run.simulate import simulate
from baxter_nash.diagrams.config.yaml_schema import ConfigError

SYSTEM_EXACT = "the ideal arm, exactly modelled, continuous (no hardware effects)"
SYSTEM_MODEL_ERROR = ("the ideal arm with the scenario's plant error (its link errors, mass "
                      "and payload), continuous, without the twin's hardware effects")
SYSTEM_MARGINS = "the ideal arm, continuous, its masses scaled or a payload added"
NOISE_RAD = 1e-6  # the accuracy to which the simulated error matches the linear prediction
MIN_MASS_SCALE = 1.0 / 64.0


def _infinite(scenario):
    c = scenario.controller
    return dataclasses.replace(scenario, controller=dataclasses.replace(c, horizon="infinite"))


def _exact(scenario):
    """The scenario's game on the ideal, exactly modelled, continuous arm."""
    return eq.exact_counterpart(_infinite(scenario))


def _equilibrium_section(exact, A_cl):
    A_e, v_eq, _ = eq.linearized_loop(exact)
    return dict(
        posture=exact.arm_description.home.tolist(),
        eigenvalues_drake=[[z.real, z.imag] for z in lin.sorted_eigenvalues(A_e)],
        eigenvalues_analytic=[[z.real, z.imag] for z in lin.sorted_eigenvalues(A_cl)],
        eigenvalue_distance=lin.eigenvalue_distance(A_e, A_cl),
        matrix_difference=float(np.max(np.abs(A_e - A_cl))),
        verdict=v_eq.text(), stable=v_eq.stable, spectral_abscissa=v_eq.spectral_abscissa,
        system=SYSTEM_EXACT)


def _taylor_section(exact, run, A_cl, instants):
    loop = run.loop
    ctx = loop.diagram.CreateDefaultContext()
    idx = lin.state_indices(loop.diagram, ctx, loop.plant)
    alpha = exact.controller.alpha * np.eye(loop.n)
    rows = []
    for t in instants:
        k = int(np.argmin(np.abs(run.t - t)))
        ctx.SetTime(float(run.t[k]))
        loop.plant.SetPositionsAndVelocities(loop.plant.GetMyMutableContextFromRoot(ctx),
                                             np.concatenate([run.q[k], run.v[k]]))
        A_t = lin.taylor_error_dynamics(loop.diagram, ctx, idx, alpha)
        rows.append(dict(t=float(run.t[k]), matrix_difference=float(np.max(np.abs(A_t - A_cl))),
                         eigenvalue_distance=lin.eigenvalue_distance(A_t, A_cl)))
    return rows


def _lyapunov_section(run, setup):
    game, sol = setup.lq_game, setup.solution
    X, xmin = lin.lyapunov_certificate(sol.A_cl)
    E = run.series["e"]
    V = np.einsum("ti,ij,tj->t", E, X, E)
    floor = float(np.linalg.eigvalsh(X)[-1]) * NOISE_RAD**2
    dec, inc, count = lin.decrease_check(V, floor)
    players = []
    for i, P in enumerate(sol.P):
        W = game.Q[i] + sum(sol.K[j].T @ game.R[i][j] @ sol.K[j] for j in range(game.N))
        wmin = float(np.linalg.eigvalsh(0.5 * (W + W.T))[0])
        Vi = np.einsum("ti,ij,tj->t", E, P, E)
        d_i, inc_i, _ = lin.decrease_check(Vi, float(np.max(np.abs(np.linalg.eigvalsh(P))))
                                           * NOISE_RAD**2)
        players.append(dict(player=i + 1, W_min_eigenvalue=wmin, theory_says_decreasing=wmin > 0,
                            decreasing=d_i, largest_increase=inc_i))
    return dict(X_min_eigenvalue=xmin, X_positive_definite=xmin > 0, V_decreasing=dec,
                largest_increase=inc, samples_checked=count, floor=floor, players=players)


def _configured_section(scenario, A_cl):
    config = as_welded(_infinite(scenario))
    try:
        A_m, v_m, x_m = eq.linearized_loop(config)
        out = dict(verdict=v_m.text(), stable=v_m.stable, spectral_abscissa=v_m.spectral_abscissa,
                   equilibrium_offset_rad=eq.offset_from_home(x_m, config.arm_description),
                   offending=[[z.real, z.imag] for z in v_m.offending])
    except eq.NoEquilibrium as exc:
        out = dict(verdict=f"UNSTABLE: {exc}", stable=False)
    out["holding_branch"] = eq.branch_point(lambda t: eq.interpolated(config, t), 0.0, 1.0, A_cl,
                                            name="the fraction of the configured model error")
    out["system"] = SYSTEM_MODEL_ERROR
    return out


def _margins_section(exact, A_cl, samples):
    mass = lambda v: eq.with_plant(exact, mass_scale=v)            # noqa: E731
    inverse = lambda r: eq.with_plant(exact, mass_scale=1.0 / r)   # noqa: E731
    payload = lambda m: eq.with_plant(exact, payload_kg=m)         # noqa: E731
    makers = dict(mass_scale=(mass, 1.0), payload_kg=(payload, 0.0))
    moves = [dict(error=key, value=val, **eq.branch_point(makers[key][0], makers[key][1], val, A_cl,
                                                          name=key))
             for key, values in samples.items() for val in values]
    stable = eq.model_error_margins(exact)
    within = eq.model_error_margins(exact, max_sag=eq.SAG_RAD)
    (m_max, m_br, q_m), (p_max, p_br, q_p) = stable["mass_scale"], stable["payload_kg"]
    inv_max, inv_br, _ = eq.margin(inverse, 1.0, 1.0 / MIN_MASS_SCALE, "geometric")
    limits = {}
    for name, make, value, bracketed, q in (("mass_scale_max", mass, m_max, m_br, q_m),
                                            ("payload_kg_max", payload, p_max, p_br, q_p)):
        if bracketed:
            limits[name] = eq.failure_reason(make(eq.just_beyond(value)), q)
    return dict(
        system=SYSTEM_MARGINS, eigenvalue_moves=moves,
        mass_scale_max=m_max, mass_scale_bracketed=m_br,
        mass_scale_max_sag_rad=eq.offset_from_home(q_m, exact.arm_description),
        mass_scale_min=1.0 / inv_max, mass_scale_min_bracketed=inv_br,
        payload_kg_max=p_max, payload_bracketed=p_br,
        payload_max_sag_rad=eq.offset_from_home(q_p, exact.arm_description),
        limited_by=limits, sag_limit_rad=eq.SAG_RAD,
        mass_scale_max_within_sag=within["mass_scale"][0],
        payload_kg_max_within_sag=within["payload_kg"][0],
        note="largest true/model mass-and-inertia ratio, and largest unmodelled "
             "gripper payload, for which Drake's linearisation at the holding "
             "equilibrium stays stable; the equilibrium is followed from the exact "
             "model (continuation, then bisection; 'bracketed' false: stable up to "
             "the bound); *_sag_rad: how far that equilibrium is from q_des")


SCHEMA = "baxter-nash/stability/2"


def stability_report(scenario, instants=(1.0, 4.0, 8.0, 12.0, 16.0, 19.0), margins=True,
                     samples=None, check_delay_s=None, progress=None):
    """Every check of the module docstring, as a JSON-ready dict (see README); on the
    twin also its sampled, delayed loop (diagrams.stability.sampled), its delay margin
    simulated for check_delay_s on either side when given. progress(text): told each
    stage as it starts."""
    say = progress or (lambda text: None)
    scenario.validate()
    if not isinstance(scenario.controller, Nash):
        raise ConfigError(f"controller: the stability report linearises the Nash error system; "
                          f"got !{type(scenario.controller).__name__}; use a !Nash controller")
    exact = _exact(scenario)
    say("simulating the exactly modelled ideal arm")
    run = simulate(dataclasses.replace(exact, duration=max(max(instants) + 1.0, 20.0)))
    setup = run.loop.controller.setup
    A_cl = setup.solution.A_cl
    say("linearising it (Linearize, FirstOrderTaylorApproximation, Lyapunov)")
    report = {"schema": SCHEMA, "config": scenario.as_dict(),
              "equilibrium": _equilibrium_section(exact, A_cl),
              "trajectory_taylor": _taylor_section(exact, run, A_cl, instants),
              "lyapunov": _lyapunov_section(run, setup)}
    if not scenario.exact_model:
        say("following the holding equilibrium to the configured model error")
        report["configured_model_error"] = _configured_section(scenario, A_cl)
    if margins:
        say("searching the model-error margins")
        samples = samples or dict(mass_scale=[0.5, 1.05, 1.5, 2.0], payload_kg=[0.5, 1.0, 2.0])
        report["margins"] = _margins_section(exact, A_cl, samples)
    if not scenario.hardware.is_ideal:
        report["twin"] = twin_section(_infinite(scenario), setup.lq_game, setup.solution,
                                      check_delay_s, say)
    return report


def _format_margins(m):
    lines = [f"  Model errors (true arm vs controller's model) on {m['system']}:"]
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
    return lines


def _format_configured(c):
    b = c["holding_branch"]
    return [f"  {c['system'][0].upper()}{c['system'][1:]}:",
            f"    at the equilibrium found from q_des: {c['verdict']}",
            "    on the holding branch followed from the exact model: "
            + (b["note"] if "note" in b else
               f"stable: {b['stable']}, spectral abscissa {b['spectral_abscissa']:.4f}, "
               f"held posture {b['equilibrium_offset_rad']:.3f} rad off")]


def format_report(r):
    """A plain-text table of a stability report."""
    e = r["equilibrium"]
    lines = ["Closed-loop stability (Drake Linearize vs analytic A_cl = A - sum B_i K_i)",
             f"  {e['system']}: at the held posture, {e['verdict']}",
             f"  eigenvalue distance {e['eigenvalue_distance']:.2e}, "
             f"matrix difference {e['matrix_difference']:.2e}",
             f"  {'#':>3} {'Drake':>26} {'analytic':>26}"]
    for k, (a, b) in enumerate(zip(e["eigenvalues_drake"], e["eigenvalues_analytic"])):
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
        lines += _format_configured(r["configured_model_error"])
    if "margins" in r:
        lines += _format_margins(r["margins"])
    if "twin" in r:
        lines += _format_twin(r["twin"])
    return "\n".join(lines)


def _format_twin(t):
    lines = []
    g = t["drake"]
    if not g["applies"]:
        lines.append(f"  The twin's loop: Drake's linearisation does not apply: {g['reason']}")
    else:
        m = g["largest_stable_command_latency_s"]
        margin = ("stable at every latency" if g["stable_at_every_latency"] else
                  "none (unstable at 0)" if m is None else
                  f"{m:.3f} s ({g['largest_stable_command_latency_periods']} "
                  f"periods; the roots cross at {g['crossing_frequency_rad_s']:.3f} rad/s)")
        lines += [f"  The twin's loop as run simulates it, linearised by Drake at the held "
                  f"posture ({g['states']} states, {g['equilibrium_offset_rad']:.4f} rad off "
                  "home):",
                  f"    at its command latency {1e3 * g['command_latency_s']:.1f} ms (plus "
                  f"{1e3 * g['measurement_age_s']:.1f} ms measurement age): spectral radius "
                  f"{g['spectral_radius']:.6f}, {'stable' if g['stable'] else 'UNSTABLE'}, "
                  f"slowest rate {g['slowest_rate_per_s']:.4f} 1/s",
                  f"    delay margin (largest command latency kept stable): {margin}"]
        if g.get("world"):
            lines.append(f"    linearised in {g['world']}")
        if g["left_out"]:
            lines.append("    left out of the linearisation: " + "; ".join(g["left_out"]))
        for c in g.get("simulated_check", []):
            speeds = ", ".join(f"{v:.3g}" for v in c["largest_speed_by_span"])
            lines.append(f"    simulated at {c['factor']:g} x the margin "
                         f"({1e3 * c['latency_s']:.0f} ms), through the task and holding after "
                         f"it: the motion {c['verdict']} (largest joint speed by span of the "
                         f"hold {speeds} rad/s; {c['status']})")
    d = t.get("error_system_delay")
    if d:
        lines.append(f"  The nominal error system sampled at {1e3 * d['control_period_s']:g} ms "
                     "with a pure loop delay (no lag, filter, friction or model error):")
        lines.append(f"    at the loop delay {1e3 * d['loop_delay_s']:.1f} ms "
                     f"({d['loop_delay_periods']} periods): spectral radius "
                     f"{d['predicted_spectral_radius']:.6f}; largest loop delay kept stable: "
                     + (f"{d['largest_stable_delay_s']:.3f} s"
                        if d["largest_stable_delay_s"] is not None else "none (unstable at 0)"))
    return lines


def write_report(report, path):
    with open(path, "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
