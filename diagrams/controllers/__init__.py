"""The controller slot's choices (tags of the scenario's `controller:`), see `base`."""

import typing

from .base import ControllerInputs, ControllerOutputs, GameSetup
from .inverse_dynamics_pd import InverseDynamicsPD
from .nash import GameWeights, Nash

CONTROLLERS = (Nash, InverseDynamicsPD)
Controller = typing.Union[CONTROLLERS]

__all__ = ["ControllerInputs", "ControllerOutputs", "GameSetup", "Nash", "GameWeights",
           "InverseDynamicsPD", "CONTROLLERS", "Controller"]
