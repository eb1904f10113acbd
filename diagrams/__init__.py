"""The diagram layer: the scenario, its slots, the one closed-loop builder and what runs it.

Subpackages, each importing only the ones listed before it:
`config` (typed YAML, validators); the slots `controllers`, `hardware`, `world` and the
`arm` module; `scenario`; `loop` (the builder, the planned task, the replay); `run`
(simulate, metrics, figures, output files); `stability` (equilibria, linearisations,
margins, the report, solve); `campaign` (plan, Dask run, store, summary); `studies`
(comparison, twin effects, performance); `cli` (the console entry point).
"""

from baxter_nash.diagrams.arm import ArmDeviation
from baxter_nash.diagrams.config.yaml_schema import ConfigError
from baxter_nash.diagrams.controllers import (GameWeights, InverseDynamicsPD, Nash, NashIntegral,
                                              PDGravity, TeamLQR)
from baxter_nash.diagrams.hardware import Hardware
from baxter_nash.diagrams.world import Contact, Grasp, Welded
from baxter_nash.diagrams.world import contact
from baxter_nash.diagrams.scenario import Scenario, dump_scenario, load_scenario
from baxter_nash.diagrams.loop.closed_loop import ClosedLoop, build_closed_loop, initial_state
from baxter_nash.diagrams.loop.task import Plan, PlanningError, plan_pick_and_place
from baxter_nash.diagrams.run.simulate import (RunStatus, SimulationResult, make_simulator,
                                               run_loop, simulate)

__all__ = ["ArmDeviation", "ConfigError", "GameWeights", "InverseDynamicsPD", "Nash",
           "NashIntegral", "PDGravity", "TeamLQR", "Hardware", "Contact", "Grasp", "Welded",
           "contact", "Scenario", "dump_scenario", "load_scenario", "ClosedLoop",
           "build_closed_loop", "initial_state", "Plan", "PlanningError",
           "plan_pick_and_place", "RunStatus", "SimulationResult", "make_simulator",
           "run_loop", "simulate"]
