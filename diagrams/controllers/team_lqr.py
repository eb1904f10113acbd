"""The cooperative (Pareto) baseline: the same players, one designer minimising their sum."""

from dataclasses import dataclass, field

from baxter_nash import models
from baxter_nash.analysis import team

from baxter_nash.diagrams.controllers.base import SolvedGames
from baxter_nash.diagrams.controllers.feedback import GameController, add_game_controller
from baxter_nash.diagrams.controllers.nash import Nash, validate_borrowed_game

_SOLVED = SolvedGames()


@dataclass
class TeamLQR(GameController):
    """Drake's LinearQuadraticRegulator on the paper's error system, minimising
    J_1 + ... + J_N of `game` with all inputs at once (analysis.team); the gains split
    per player, the loop built as the Nash one is. game: the Nash settings whose
    weights (and alpha) the team shares."""

    game: Nash = field(default_factory=Nash)

    def validate(self, prefix, n_joints):
        validate_borrowed_game(self.game, f"{prefix}.game", "the team LQR", n_joints,
                               infinite_only=True)
        return self

    def validate_arm(self, prefix, arm):
        self.game.validate_arm(f"{prefix}.game", arm)
        return self

    def solve(self, duration=None, arm=models.BAXTER):
        """(LQ game, the team's solution) on `arm`, cached (bounded)."""
        def solve():
            game = self.game.lq_game(prefix="controller.game", arm=arm)
            return game, team.solve_team(game)
        return _SOLVED.get((repr(self.game), arm.url), solve)

    def label(self):
        return "TeamLQR"

    def add_to(self, builder, inputs):
        game, solution = self.solve(arm=inputs.arm)
        return add_game_controller(builder, inputs, game, solution, self.game.alpha)
