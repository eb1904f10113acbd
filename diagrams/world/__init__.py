"""The world slot: the simulated arm and its scene, a tag of the scenario's `world:`.

`!Welded {}` (welded.py): the block welded, a continuous plant for exact checks and
Drake's linearisation. `!Contact {grasp: ...}` (contact.py): the gripper, the free block
and the grasp on a discrete plant, and the task's verdict. Each world offers what the
builder (add_to, command_with_task, add_task, gripper_opening, plan_inputs), the simulator
set-up (set_initial_state), the metrics (metrics) and the linearisation
(welded_counterpart, ideal_plant_config) need of it; a test adds a world of its own.
"""

import typing

from baxter_nash.diagrams.world.contact import Contact, Grasp
from baxter_nash.diagrams.world.parts import WorldParts
from baxter_nash.diagrams.world.welded import Welded, default_plant_config

WORLDS = (Welded, Contact)
World = typing.Union[WORLDS]

__all__ = ["Welded", "Contact", "Grasp", "WorldParts", "WORLDS", "World",
           "default_plant_config"]
