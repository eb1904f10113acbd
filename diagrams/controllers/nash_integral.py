"""The project's answer to the sag: the paper's game on the error system augmented with
the integral of e1, so that a constant model error leaves no steady error."""

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from baxter_nash import analysis as an
from baxter_nash import models
from baxter_nash.analysis import box_design, games
from baxter_nash.systems import ErrorIntegrator

from baxter_nash.diagrams.controllers.gravity import add_plus_gravity
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.controllers.base import GameSetup, SolvedGames, initial_error
from baxter_nash.diagrams.controllers.feedback import (add_computed_torque, add_players,
                                                      add_tracking_error, GameController,
                                                      game_outputs)
from baxter_nash.diagrams.controllers.nash import Nash, validate_borrowed_game
from baxter_nash.diagrams.config.validators import check_number

_SOLVED = SolvedGames()


@dataclass
class NashIntegral(GameController):
    """u_i = -K_i [z; e1; e2] with z = int e1 (anti-windup at the effort limits).

    game: the Nash settings (weights, players, alpha) extended with the integral;
    r_scale: per joint s_j (one value: every joint), every R_ij becoming
    diag(s)^1/2 R_ij diag(s)^1/2; integral_weight: per joint, player 1's weight on z (one
    value: every joint; the other players weigh z half as much, as Q22 = Q11 / 2). Both
    empty: the design for the default uncertainty box (analysis.box_design,
    `baxter-nash design`), which `baxter-nash design` re-derives. The augmented game is
    solved and certified by the project's own coupled-Riccati solver. cancel_damping:
    the law cancels the model's joint damping (as eq. (8) does); false (the default)
    leaves it to act, as an arm whose torque loop is slower than a joint damps itself
    needs (the twin's W2: M/d = 0.86 ms against a 20 Hz lag), and the design accounts
    for it.
    """

    game: Nash = field(default_factory=Nash)
    r_scale: list[float] = field(default_factory=list)
    integral_weight: list[float] = field(default_factory=list)
    anti_windup: bool = True
    cancel_damping: bool = False

    def validate(self, prefix, n_joints):
        validate_borrowed_game(self.game, f"{prefix}.game", "NashIntegral", n_joints,
                               infinite_only=True)
        for name, low, high in (("r_scale", 0.0, 1e6), ("integral_weight", 0.0, 1e12)):
            values = getattr(self, name)
            if len(values) not in (0, 1, n_joints):
                raise ConfigError(f"{prefix}.{name}: {values!r} is invalid; give one value per "
                                  f"joint ({n_joints}), one for every joint, or [] for the "
                                  "default box's design")
            for k, v in enumerate(values):
                check_number(f"{prefix}.{name}[{k}]", v, low, high, low_open=name == "r_scale")
        if bool(self.r_scale) != bool(self.integral_weight):
            raise ConfigError(f"{prefix}: r_scale {self.r_scale!r} and integral_weight "
                              f"{self.integral_weight!r} go together; give both, or neither "
                              "for the default box's design")
        return self

    def weights(self, arm):
        """(per player, the per-joint integral weights; per-joint r_scale) on `arm`, the
        arm's default box design (its description's integral levels) where not given."""
        n = arm.n_joints
        default_scale, default_w = box_design.design_of_levels(arm.integral_levels)
        scale = np.broadcast_to(np.asarray(self.r_scale or default_scale, dtype=float), (n,))
        w = np.broadcast_to(np.asarray(self.integral_weight or default_w, dtype=float), (n,))
        return [w] + [0.5 * w] * (self.game.n_players - 1), scale

    def validate_arm(self, prefix, arm):
        self.game.validate_arm(f"{prefix}.game", arm)
        return self

    def solve(self, duration=None, arm=models.BAXTER):
        """(LQ game, solution) of the integral-augmented game on `arm` (cached, bounded)."""
        def solve():
            base = self.game.lq_game(prefix="controller.game", arm=arm)
            weights, scale = self.weights(arm)
            game = games.integral_game(base, weights, self.game.alpha, r_scale=scale)
            return game, an.solve_nash_care(game, tol=self.game.tolerance,
                                            max_iter=self.game.max_iterations)
        return _SOLVED.get((repr(self.game), repr(self.r_scale), repr(self.integral_weight),
                            arm.url), solve)

    def label(self):
        return "NashIntegral"

    def add_to(self, builder, inputs):
        game, solution = self.solve(arm=inputs.arm)
        n = inputs.n
        error = add_tracking_error(builder, inputs, self.game.alpha * np.eye(n))
        integrator = builder.AddNamedSystem("error_integral", ErrorIntegrator(
            inputs.effort_limits if self.anti_windup else np.full(n, np.inf),
            inputs.control_period))
        split = builder.AddNamedSystem("e_parts", Demultiplexer([n, n]))
        builder.Connect(error.e, split.get_input_port())
        builder.Connect(split.get_output_port(0), integrator.e1)
        augmented = builder.AddNamedSystem("integral_error", Multiplexer([n, 2 * n]))
        builder.Connect(integrator.z, augmented.get_input_port(0))
        builder.Connect(error.e, augmented.get_input_port(1))
        e = augmented.get_output_port()
        players = add_players(builder, e, solution, game.N)
        law_inputs = inputs if self.cancel_damping else dataclasses.replace(
            inputs, model=inputs.make_model(gravity=not inputs.gravity_by_hardware,
                                            damping=False))
        torque, _ = add_computed_torque(builder, law_inputs, inputs.vdot_desired,
                                        [p.u for p in players])
        builder.Connect(_total_torque(builder, inputs, torque), integrator.torque)
        e0 = np.concatenate([np.zeros(n), initial_error(error.D, inputs.trajectory,
                                                        inputs.initial_state)])
        return game_outputs(inputs, torque, e, players, GameSetup(game, solution, e0))


def _total_torque(builder, inputs, torque):
    """The torque the joints will be asked for: the command, plus the nominal g(q) when
    the robot adds its own compensation (the anti-windup's estimate)."""
    if not inputs.gravity_by_hardware:
        return torque
    return add_plus_gravity(builder, inputs.model_with_gravity, inputs.state, torque,
                            "expected_gravity", "expected_torque")

