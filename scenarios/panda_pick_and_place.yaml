# The main job on example-robot-data's Franka Panda (`pip install '.[arms]'`), with its own
# hand as the gripper (models/arms/panda.toml, [gripper]); the Nash law on the Panda's own
# default game, on the ideal arm:
#   baxter-nash run --config scenarios/panda_pick_and_place.yaml
arm: !Description {robot: panda}
controller: !Nash {}
world: !Contact
  grasp:
    finger_force_n: 15.0     # each finger's force limit when closing (N)
    payload_known: true      # after the lift the controller's model includes the block
    dwell_s: 1.0             # rest at the block and at the place while the fingers move
plant_config:
  time_step: 0.001         # discrete plant, Drake's SAP
  discrete_contact_approximation: lagged
  contact_model: point
