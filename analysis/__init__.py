"""Pure numerics of the Nash tracking game: no Drake diagrams, no systems."""

from .certificate import NashCertificate, best_response, certify_nash, cost_matrices, game_cost
from .coupled_riccati import (NashDRESolution, NashSolution, NashSolveError,
                              solve_nash_care, solve_nash_dre, spectral_abscissa)
from .equilibria import find_equilibria
from .error_system import alpha_matrix, error_system
from .lq_game import GameSpecError, IndefiniteWeightWarning, LQGame
from . import presets

__all__ = [
    "LQGame", "GameSpecError", "IndefiniteWeightWarning", "error_system", "alpha_matrix",
    "solve_nash_care", "solve_nash_dre", "NashSolution", "NashDRESolution",
    "NashSolveError", "certify_nash", "NashCertificate", "best_response", "game_cost",
    "cost_matrices", "find_equilibria", "spectral_abscissa", "presets",
]
