"""Stability of the closed-loop diagram with Drake's Linearize, Taylor and Lyapunov tools."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla

from baxter_nash import models
from baxter_nash.analysis import continuation, linearization as st
from baxter_nash.diagrams import ArmDeviation, Nash, Scenario
from baxter_nash.diagrams.stability import equilibrium as eq
from baxter_nash.diagrams.stability import report as ds


_REPORTS = {}


def scenario(preset="paper", **changes):
    return Scenario(controller=Nash(preset=preset), **changes)


def solve_game(preset):
    return Nash(preset=preset).solve(24.0)


def _report(preset):
    if preset not in _REPORTS:
        _REPORTS[preset] = ds.stability_report(scenario(preset))
    return _REPORTS[preset]


@pytest.fixture(scope="module", params=["paper", "default"])
def report(request):
    return request.param, _report(request.param)


def _sorted(z):
    """Eigenvalues in a fixed order that rounding cannot swap: by real part, then imaginary
    part, each rounded to 1e-8 (a coincident pair's real parts differ by ~1e-14, which
    np.sort_complex would let reorder the pair's conjugates)."""
    z = np.asarray(z)
    return z[np.lexsort((np.round(z.imag, 8), np.round(z.real, 8)))]


def test_linearised_equilibrium_has_the_analytic_eigenvalues(report):
    preset, r = report
    eq = r["equilibrium"]
    assert eq["eigenvalue_distance"] <= 1e-6
    assert eq["matrix_difference"] <= 1e-6
    assert eq["stable"] and eq["spectral_abscissa"] < 0
    drake = np.array([complex(*z) for z in eq["eigenvalues_drake"]])
    assert drake.size == 14 and np.all(drake.real < 0)
    # The analytic list is the game's A_cl, computed here independently of the report.
    game, sol = solve_game(preset)
    A_cl = game.A - sum(B @ K for B, K in zip(game.B, sol.K))
    ref = np.linalg.eigvals(A_cl)
    np.testing.assert_allclose(_sorted(drake), _sorted(ref), atol=1e-6)


def test_taylor_along_the_trajectory_is_A_cl(report):
    _, r = report
    rows = r["trajectory_taylor"]
    assert len(rows) >= 5 and len({round(x["t"], 2) for x in rows}) == len(rows)
    for row in rows:
        assert row["matrix_difference"] <= 1e-6, row


def test_lyapunov_certificate_and_decrease(report):
    preset, r = report
    ly = r["lyapunov"]
    assert ly["X_positive_definite"] and ly["X_min_eigenvalue"] > 0
    assert ly["V_decreasing"] and ly["samples_checked"] > 500
    for p in ly["players"]:
        if p["theory_says_decreasing"]:
            assert p["decreasing"], p


def test_drake_lyapunov_solution_against_scipy():
    game, sol = solve_game("paper")
    X, xmin = st.lyapunov_certificate(sol.A_cl)
    ref = sla.solve_continuous_lyapunov(sol.A_cl.T, -np.eye(14))
    np.testing.assert_allclose(X, ref, rtol=1e-9, atol=1e-12)
    assert xmin == pytest.approx(np.linalg.eigvalsh(ref)[0], rel=1e-9)


def test_margins_are_bracketed_and_consistent(report):
    preset, r = report
    m = r["margins"]
    game, sol = solve_game(preset)
    exact = scenario(preset)
    mass = lambda v: dataclasses.replace(exact, plant=ArmDeviation(mass_scale=v))      # noqa: E731
    payload = lambda v: dataclasses.replace(exact, plant=ArmDeviation(payload_kg=v))   # noqa: E731
    assert m["mass_scale_bracketed"] and m["payload_bracketed"]
    assert 1.0 < m["mass_scale_max"] and m["mass_scale_min"] < 1.0 and m["payload_kg_max"] > 0
    # On the branch followed from the exact model: stable at each margin, lost just past it.
    for make, nominal, value in ((mass, 1.0, m["mass_scale_max"]),
                                 (payload, 0.0, m["payload_kg_max"])):
        at = eq.branch_point(make, nominal, value, sol.A_cl)
        assert at["stable"], at
        past = eq.branch_point(make, nominal, value * 1.02 + 1e-3, sol.A_cl)
        assert not past["stable"], past
    assert set(m["limited_by"]) == {"mass_scale_max", "payload_kg_max"}
    # The posture-keeping margins: within SAG_RAD at the margin, beyond it a little past.
    for make, nominal, value in ((mass, 1.0, m["mass_scale_max_within_sag"]),
                                 (payload, 0.0, m["payload_kg_max_within_sag"])):
        assert eq.branch_point(make, nominal, value, sol.A_cl)[
            "equilibrium_offset_rad"] <= eq.SAG_RAD
        assert eq.branch_point(make, nominal, value * 1.05 + 1e-3, sol.A_cl)[
            "equilibrium_offset_rad"] > eq.SAG_RAD


def test_linearize_with_model_error_against_finite_differences():
    """A second method for the mismatched loop: central differences of the diagram's
    own derivatives at the equilibrium Drake's Linearize was taken about."""
    cfg = scenario(plant=ArmDeviation(payload_kg=0.3))
    loop, ctx, u = eq.equilibrium_loop(cfg)
    x = np.concatenate([u[:7], np.zeros(7)])
    diagram = loop.diagram
    idx = st.state_indices(diagram, ctx, loop.plant)
    A_e, A_x = st.linearize_error_dynamics(diagram, ctx, idx, cfg.controller.alpha * np.eye(7))
    pc = loop.plant.GetMyMutableContextFromRoot(ctx)
    J = np.empty((14, 14))
    eps = 1e-6
    for k in range(14):
        d = np.zeros(14)
        d[k] = eps
        loop.plant.SetPositionsAndVelocities(pc, x + d)
        fp = diagram.EvalTimeDerivatives(ctx).CopyToVector()[idx]
        loop.plant.SetPositionsAndVelocities(pc, x - d)
        fm = diagram.EvalTimeDerivatives(ctx).CopyToVector()[idx]
        J[:, k] = (fp - fm) / (2 * eps)
    np.testing.assert_allclose(A_x, J, atol=1e-5 * np.max(np.abs(J)))
    assert np.max(np.abs(x[:7] - models.ARM.home)) > 1e-4     # it did move the equilibrium


def test_unstable_configuration_gets_a_verdict_not_a_crash():
    cfg = scenario(plant=ArmDeviation(mass_scale=2.0))
    r = ds.stability_report(cfg, margins=False, instants=(1.0, 5.0))
    v = r["configured_model_error"]
    assert v["stable"] is False
    assert v["verdict"].startswith("UNSTABLE")
    assert v["offending"] and all(z[0] >= 0 for z in v["offending"])
    assert "UNSTABLE" in ds.format_report(r)
    # Followed from the exact model, the holding equilibrium leaves the joint limits first.
    assert v["holding_branch"]["stable"] is False
    assert "outside the joint limits" in v["holding_branch"]["note"]
    ok = ds.stability_report(scenario(plant=ArmDeviation(payload_kg=0.01)),
                             margins=False, instants=(1.0, 5.0))["configured_model_error"]
    assert ok["stable"] and ok["holding_branch"]["stable"]
    assert ok["holding_branch"]["equilibrium_offset_rad"] < 0.05


def test_follow_branch_finds_the_edge_without_jumping():
    # A solver that only converges from a guess within 0.3 of the answer, on a branch
    # that is stable below 3.7: the continuation must creep up to 3.7, not stop early.
    def evaluate(v, guess):
        guess = 0.0 if guess is None else guess
        if abs(v - guess) > 0.3:
            return False, None
        return v < 3.7, v
    v, bracketed, state = continuation.follow_branch(evaluate, 0.0, 100.0, spacing="linear", tol=1e-6)
    assert bracketed and v == pytest.approx(3.7, abs=1e-5) and state == v
    # Downwards, geometric: stable above 0.2.
    v, bracketed, _ = continuation.follow_branch(lambda v, g: (v > 0.2, v), 1.0, 1e-3, tol=1e-6)
    assert bracketed and v == pytest.approx(0.2, rel=1e-5)
    v, bracketed, _ = continuation.follow_branch(lambda v, g: (True, v), 1.0, 8.0)
    assert not bracketed and v == 8.0


def test_follow_branch_refuses_a_jump_to_another_branch():
    # The branch x = v exists up to 2.0; beyond it the solver, started from anywhere,
    # lands on a second branch x = v + 5. A long step from below 2 to above it "succeeds"
    # unless the move in the state gives the jump away; a steep branch (x = 30 v) must
    # still be followed with shorter steps.
    def two_branches(v, guess):
        return True, (v if v <= 2.0 else v + 5.0)
    move = lambda a, b: abs(b - a)   # noqa: E731
    v, bracketed, _ = continuation.follow_branch(two_branches, 0.0, 4.0, steps=2,
                                                 spacing="linear", tol=1e-6)
    assert not bracketed and v == 4.0            # without the guard: jumped, unnoticed
    v, bracketed, state = continuation.follow_branch(two_branches, 0.0, 4.0, steps=2,
                                                     spacing="linear", tol=1e-6,
                                                     distance=move, max_move=0.5)
    assert bracketed and v == pytest.approx(2.0, abs=1e-5) and state <= 2.0
    v, bracketed, _ = continuation.follow_branch(lambda v, g: (True, 30 * v), 0.0, 1.0,
                                                 spacing="linear", distance=move, max_move=0.5)
    assert not bracketed and v == 1.0


def test_the_margin_stops_where_the_branch_first_leaves_the_joint_limits(measured):
    """The contact world's arm, carrying its gripper: continued in steps of 0.01 the
    holding equilibrium leaves E1's lower limit at a mass scale of 1.10 (and a solver
    started from there later finds another equilibrium, far away, inside the limits); the
    adaptive margin must end at that first exit, not jump past it."""
    from baxter_nash import diagrams
    from baxter_nash.diagrams.scenario import as_welded
    welded = as_welded(diagrams.load_scenario("scenarios/pick_and_place.yaml"))
    assert isinstance(welded.world, diagrams.Welded) and welded.plant.with_gripper
    mass = lambda v: eq.with_plant(welded, mass_scale=v)   # noqa: E731
    guess, first_exit = None, None
    for v in np.arange(1.0, 1.2, 0.01):
        try:
            guess = eq.equilibrium_loop(mass(float(v)), q_guess=guess)[2]
        except eq.NoEquilibrium as exc:
            first_exit = (float(v), str(exc))
            break
    assert first_exit[0] == pytest.approx(1.10) and "E1" in first_exit[1]
    value, bracketed, q = eq.margin(mass, 1.0, 64.0, "geometric")
    measured("gripper-carrying arm: first exit of a 0.01-step scan, adaptive margin",
             [first_exit[0], value])
    assert bracketed and first_exit[0] - 0.01 < value < first_exit[0]
    assert "E1" in eq.failure_reason(mass(eq.just_beyond(value)), q)
    # The eight-step walk to a sampled error (the report's "mass_scale = 1.5" line) too.
    game, sol = Nash(preset="paper").solve(24.0)
    A_cl = game.A - sum(B @ K for B, K in zip(game.B, sol.K))
    point = eq.branch_point(mass, 1.0, 1.5, A_cl)
    assert not point["stable"] and "E1" in point["note"]
    assert f"is lost at the model error = {value:.4g}" in point["note"]
