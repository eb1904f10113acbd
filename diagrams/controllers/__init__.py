"""The controller slot's choices (tags of the scenario's `controller:`), see `base`."""

import typing

from .base import ControllerInputs, ControllerOutputs, GameSetup
from .inverse_dynamics_pd import InverseDynamicsPD
from .nash import GameWeights, Nash
from .nash_integral import NashIntegral
from .pd_gravity import PDGravity
from .team_lqr import TeamLQR

CONTROLLERS = (Nash, NashIntegral, TeamLQR, InverseDynamicsPD, PDGravity)
Controller = typing.Union[CONTROLLERS]

__all__ = ["ControllerInputs", "ControllerOutputs", "GameSetup", "Nash", "GameWeights",
           "NashIntegral", "TeamLQR", "InverseDynamicsPD", "PDGravity", "CONTROLLERS",
           "Controller"]
