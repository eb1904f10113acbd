"""The scenario: config, the closed-loop builder and the simulation."""

from .config import ConfigError, GameWeights, ModelConfig, ScenarioConfig, load_config
from .pick_and_place import (Handles, build_idc_reference, build_pick_and_place,
                             initial_state, make_arm_plant, solve_game)
from .simulate import SimulationResult, make_simulator, simulate, write_outputs
from .task import Plan, PlanningError, plan_pick_and_place

__all__ = ["ConfigError", "GameWeights", "ModelConfig", "ScenarioConfig", "load_config", "Handles",
           "build_idc_reference", "build_pick_and_place", "initial_state", "make_arm_plant",
           "solve_game", "SimulationResult", "make_simulator", "simulate", "write_outputs",
           "Plan", "PlanningError", "plan_pick_and_place"]
