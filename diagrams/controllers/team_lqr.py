"""The cooperative (Pareto) baseline: the same players, one designer minimising their sum."""

from dataclasses import dataclass, field

from baxter_nash.analysis import team

from baxter_nash.diagrams.controllers.feedback import add_game_controller
from baxter_nash.diagrams.controllers.nash import Nash, validate_borrowed_game

_SOLVED = {}


@dataclass
class TeamLQR:
    """Drake's LinearQuadraticRegulator on the paper's error system, minimising
    J_1 + ... + J_N of `game` with all inputs at once (analysis.team); the gains split
    per player, the loop built as the Nash one is. game: the Nash settings whose
    weights (and alpha) the team shares."""

    game: Nash = field(default_factory=Nash)

    def validate(self, prefix="controller"):
        validate_borrowed_game(self.game, f"{prefix}.game", "the team LQR", infinite_only=True)
        return self

    def solve(self, duration=None):
        key = repr(self.game)
        if key not in _SOLVED:
            game = self.game.game(prefix="controller.game")
            _SOLVED[key] = (game, team.solve_team(game))
        return _SOLVED[key]

    def add_to(self, builder, inputs):
        game, solution = self.solve()
        return add_game_controller(builder, inputs, game, solution, self.game.alpha)
