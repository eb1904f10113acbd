"""The scenario, the one closed-loop builder with its two slots, and what runs it.

Modules: `scenario` (the YAML scenario), `controllers` (the controller slot), `hardware`
and `twin` (the hardware slot), `world`, `task` (the planned pick-and-place),
`closed_loop` (`build_closed_loop`), `simulate`, `metrics`, `outputs`, `departures`,
`equilibrium` and `stability_report`, `figures`, `replay`, `cli` (the console entry point).
"""

from baxter_nash.diagrams.loop.closed_loop import ClosedLoop, build_closed_loop, initial_state
from baxter_nash.diagrams.controllers import GameWeights, InverseDynamicsPD, Nash, NashIntegral, PDGravity, TeamLQR
from baxter_nash.diagrams.hardware.config import Hardware
from baxter_nash.diagrams.scenario import ArmModel, Scenario, dump_scenario, load_scenario
from baxter_nash.diagrams.run.simulate import RunStatus, SimulationResult, make_simulator, run_loop, simulate
from baxter_nash.diagrams.loop.task import Plan, PlanningError, plan_pick_and_place
from baxter_nash.diagrams.world import contact
from baxter_nash.diagrams.config.yaml_schema import ConfigError

__all__ = ["ClosedLoop", "build_closed_loop", "initial_state", "GameWeights",
           "InverseDynamicsPD", "Nash", "NashIntegral", "PDGravity", "TeamLQR", "Hardware", "ArmModel", "Scenario", "dump_scenario",
           "load_scenario", "RunStatus", "SimulationResult", "make_simulator", "run_loop",
           "simulate", "Plan", "PlanningError", "plan_pick_and_place", "ConfigError"]
