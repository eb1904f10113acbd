"""The controller slot's choices (tags of the scenario's `controller:`), see `base`."""

import typing

from baxter_nash.diagrams.controllers.base import (ControllerInputs, ControllerOutputs, GameSetup,
                                                  LinearDesign, label_of)
from baxter_nash.diagrams.controllers.inverse_dynamics_pd import InverseDynamicsPD
from baxter_nash.diagrams.controllers.nash import GameWeights, Nash
from baxter_nash.diagrams.controllers.nash_integral import NashIntegral
from baxter_nash.diagrams.controllers.pd_gravity import PDGravity
from baxter_nash.diagrams.controllers.team_lqr import TeamLQR

CONTROLLERS = (Nash, NashIntegral, TeamLQR, InverseDynamicsPD, PDGravity)
Controller = typing.Union[CONTROLLERS]

__all__ = ["ControllerInputs", "ControllerOutputs", "GameSetup", "Nash", "GameWeights",
           "NashIntegral", "TeamLQR", "InverseDynamicsPD", "PDGravity", "CONTROLLERS",
           "Controller", "LinearDesign", "label_of"]
