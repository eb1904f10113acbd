# The main job (bash scripts/run.sh): the paper's Nash law on the ideal arm, picking the
# block with the gripper, carrying it over the obstacle and setting it on the marker,
# by contact physics (README, "A pick-and-place with contact").
controller: !Nash {preset: paper}
world: !Contact
  grasp:
    finger_force_n: 15.0     # each finger's force limit when closing (N)
    payload_known: true      # after the lift the controller's model includes the block
    dwell_s: 1.0             # rest at the block and at the place while the fingers move
plant_config:
  time_step: 0.001         # discrete plant, Drake's SAP
  discrete_contact_approximation: lagged
  contact_model: point
