"""The project's answer to the sag: the paper's game on the error system augmented with
the integral of e1, so that a constant model error leaves no steady error."""

import dataclasses
import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from baxter_nash import analysis as an
from baxter_nash.analysis import games, integral_design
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
    integral_weights: each player's weight on z (empty: the derived design's
    (w, w/2), analysis.integral_design); r_scale: every R_ij times this (None: the
    derived design's). The augmented game is solved and certified by the project's own
    coupled-Riccati solver. cancel_damping: the law cancels the model's joint damping
    (as eq. (8) does); false leaves it to act, for an arm whose torque loop is slower
    than a joint damps itself (the twin's W2: M/d = 0.86 ms against a 20 Hz lag).
    """

    game: Nash = field(default_factory=Nash)
    integral_weights: list[float] = field(default_factory=list)
    r_scale: typing.Optional[float] = None
    anti_windup: bool = True
    cancel_damping: bool = True

    def validate(self, prefix, n_joints):
        validate_borrowed_game(self.game, f"{prefix}.game", "NashIntegral", n_joints,
                               infinite_only=True)
        players = self.game.n_players
        if self.integral_weights and len(self.integral_weights) != players:
            raise ConfigError(f"{prefix}.integral_weights: {self.integral_weights!r} is invalid; "
                              f"give one weight per player ({players}), or [] for the derived "
                              "design")
        for k, w in enumerate(self.integral_weights):
            check_number(f"{prefix}.integral_weights[{k}]", w, 0.0, 1e9, low_open=False)
        if self.r_scale is not None:
            check_number(f"{prefix}.r_scale", self.r_scale, 0.0, 1e6)
        return self

    def weights(self):
        """(integral weights per player, r_scale), the derived design where not given."""
        w = integral_design.INTEGRAL_WEIGHT
        derived = [w] + [w / 2] * (self.game.n_players - 1)
        return (list(self.integral_weights) or derived,
                integral_design.R_SCALE if self.r_scale is None else self.r_scale)

    def solve(self, duration=None):
        """(LQ game, solution) of the integral-augmented game (cached, bounded)."""
        def solve():
            weights, scale = self.weights()
            base = self.game.lq_game(prefix="controller.game")
            game = games.integral_game(base, weights, self.game.alpha, r_scale=scale)
            return game, an.solve_nash_care(game, tol=self.game.tolerance,
                                            max_iter=self.game.max_iterations)
        return _SOLVED.get((repr(self.game), repr(self.weights())), solve)

    def label(self):
        return "NashIntegral"

    def add_to(self, builder, inputs):
        game, solution = self.solve()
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

