"""Every departure from the paper in the scenario actually run, in plain words.

The paper's open choices are made in `analysis.paper`; this module reports them for the
game the run used (preset or custom weights), with numbers measured from its matrices.
"""

from __future__ import annotations

import numpy as np

from baxter_nash import models
from baxter_nash.analysis import paper

from baxter_nash.diagrams.controllers import Nash


def _names(indices, arm):
    return ", ".join(arm.short_names[k] for k in indices)


def _state_weight_lines(controller, Q, arm):
    lam = float(np.linalg.eigvalsh(Q)[0])
    n = Q.shape[0] // 2
    bad = paper.indefinite_joints(Q, n)
    if controller.weights is not None:
        head = "Custom weights (controller.weights) replace the paper's: "
        if bad:
            return [head + f"player 1's Q is indefinite (smallest eigenvalue {lam:.4f}; the "
                    f"joint blocks of {_names(bad, arm)} are indefinite)."]
        return [head + f"player 1's Q is positive semi-definite (smallest eigenvalue {lam:.4f})."]
    if not arm.is_baxter:
        return [f"The arm is {arm.name}, not the paper's Baxter: its game is the paper's block "
                f"form (15) on the arm's own per-joint weights Q11 and L11, each joint block "
                f"of Q floored at {paper.Q_FLOOR} (smallest eigenvalue {lam:.4f})."]
    paper_lam = float(np.linalg.eigvalsh(paper.paper_Q())[0])
    line = (f"Q is claimed positive semi-definite but is indefinite: smallest eigenvalue "
            f"{paper_lam:.4f}; the joint blocks [[Q11_k, 6], [6, 0.5 Q11_k]] of "
            f"{_names(paper.indefinite_joints(paper.paper_Q()), arm)} are indefinite (Q11_k < "
            f"sqrt(72) = {np.sqrt(72):.3f}). ")
    if controller.preset_for(arm) == "paper":
        return [line + "This run (preset paper) keeps Q verbatim (allow_indefinite)."]
    return [line + f"This run (preset default) clips each joint block's eigenvalues at "
            f"{paper.Q_FLOOR} (smallest eigenvalue now {lam:.4f})."]


def _cost_weight_lines(controller):
    if controller.weights is not None:
        return ["L12 = L21' and L22 are the custom weights' l12 and l22 (the paper's L is "
                "not symmetric and its L22 is not given)."]
    L = paper.paper_L()
    return [
        "L is claimed symmetric but L12 = -6 I and L21 = 10 I are not transposes: only the "
        "symmetric part of L enters e'Le, so L12 = L21' = (L12 + L21')/2 = 2 I is used.",
        "L22 is not given: L22 = 0.5 L11 is used, by analogy with Q22 = 0.5 Q11 "
        f"(L is then positive definite, smallest eigenvalue {np.linalg.eigvalsh(L)[0]:.4f}).",
    ]


def game_departures(controller, game, solution, arm=models.BAXTER):
    """The departures of a Nash controller's game on `arm` and its solution."""
    Q = game.Q[0]
    lines = ["Hamiltonians (18)-(19) drop the 1/2 on the control terms; the gains (24)-(25) and "
             "this software use the 1/2 convention throughout."]
    lines += _state_weight_lines(controller, Q, arm)
    lines += _cost_weight_lines(controller)
    chosen = " (the project's choice, analysis.alpha_choice.choose_alpha: the gentlest " \
             "alpha that settles the paper's worst initial error, 0.05 rad on every joint, " \
             "to 1 % within 5 s with a correction inside a quarter of the effort limits)" \
        if controller.alpha == paper.ALPHA else " (set in the scenario)"
    lines.append(f"alpha is not given: alpha = {controller.alpha:g} I{chosen}.")
    if game.N != 2:
        lines.append(f"The paper has two players; this run has {game.N}.")
    P = solution.P_at(0.0)
    p_eigs = ", ".join(f"{float(np.linalg.eigvalsh(p)[0]):.4g}" for p in P)
    lines.append(f"Smallest eigenvalues of the players' value matrices P_i: {p_eigs}"
                 + (" (with Q indefinite, a player's optimal cost is negative for some "
                    "initial errors)." if min(np.linalg.eigvalsh(p)[0] for p in P) < 0 else "."))
    if solution.time_varying:
        lines.append("Finite horizon: K_i(t) from the coupled DREs (26)-(29) over the run, "
                     "P_i(T) = 0.")
    else:
        lines.append(f"The stabilising Nash solution exists (spectral abscissa "
                     f"{solution.spectral_abscissa:.4f}), so the paper's stability "
                     "claim holds for these choices.")
    return lines


def departures(loop):
    """The departures of a built closed loop's scenario, as plain-language lines."""
    scenario = loop.scenario
    controller = scenario.controller
    lines = []
    if isinstance(controller, Nash) and loop.controller.setup is not None:
        setup = loop.controller.setup
        lines += game_departures(controller, setup.lq_game, setup.solution,
                                 scenario.arm_description)
    else:
        lines.append(f"The controller is {type(controller).__name__}, not the paper's Nash "
                     "law (a comparison).")
    lines += [
        "The desired trajectory is only described: a pick-and-place over an obstacle is "
        "planned with Drake's InverseKinematics and joined by rest-to-rest quintics "
        "(diagrams/loop/task.py).",
        "(4) writes G for the gravity vector phi(q) of (1).",
    ]
    lines.append(scenario.world.description())
    if not scenario.hardware.is_ideal:
        lines.append("The arm is the experimental twin (hardware section): Baxter's torque "
                     "interface, actuators and sensors, at the levels the README documents "
                     "(published figures where they exist, assumptions otherwise).")
    return lines
