"""What a world adds to the builder: the plant with the true arm, its scene graph and the
model instances a loop wires to."""

import typing
from dataclasses import dataclass

from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from baxter_nash import models


@dataclass
class WorldParts:
    plant: MultibodyPlant
    scene_graph: typing.Optional[SceneGraph]              # None: simulated without geometry
    arm: ModelInstanceIndex
    scene: typing.Optional[ModelInstanceIndex]            # None: the welded world simulated
    gripper: typing.Optional[ModelInstanceIndex] = None   # the contact world's
    description: models.ArmDescription = models.BAXTER    # the arm's
