"""Pure numerics of the Nash tracking game: no Drake diagrams, no systems of this project.

Modules: `lq_game` (the game), `error_system` (eqs. (10)-(12), plain and integral),
`solution` (the two solution kinds), `newton`, `lyapunov`, `dre` (the solvers' parts),
`coupled_riccati` (`solve_nash_care`), `equilibria`, `certificate`, `costs`, `paper` (the
paper's weights and open choices), `games` (the project's games), `alpha_choice`,
`linearization` and `continuation` (Drake's tools on built systems), `sampled` (the
sampled, delayed loop).
"""

from baxter_nash.analysis import games
from baxter_nash.analysis import paper
from baxter_nash.analysis.certificate import (NashCertificate, best_response, certify_nash,
                                              cost_matrices, game_cost)
from baxter_nash.analysis.coupled_riccati import solve_nash_care
from baxter_nash.analysis.costs import cost_rates, running_costs
from baxter_nash.analysis.dre import solve_nash_dre
from baxter_nash.analysis.equilibria import find_equilibria, same_equilibrium
from baxter_nash.analysis.error_system import alpha_matrix, error_system, integral_error_system
from baxter_nash.analysis.lq_game import GameSpecError, IndefiniteWeightWarning, LQGame
from baxter_nash.analysis.solution import (NashDRESolution, NashSolution, NashSolveError,
                                           spectral_abscissa)

__all__ = [
    "LQGame", "GameSpecError", "IndefiniteWeightWarning", "error_system",
    "integral_error_system", "alpha_matrix", "solve_nash_care", "solve_nash_dre",
    "NashSolution", "NashDRESolution", "NashSolveError", "certify_nash", "NashCertificate",
    "best_response", "game_cost", "cost_matrices", "cost_rates", "running_costs",
    "find_equilibria", "same_equilibrium", "spectral_abscissa", "games", "paper",
]
