# Controllers compared on example-robot-data's UR5 (`pip install '.[arms]'`):
#   baxter-nash compare --config scenarios/ur5_compare.yaml --out outputs/ur5_compare
# Each controller on the ideal arm exactly modelled and on the ideal arm 10 % heavier than
# its model with 0.5 kg it does not know about. The games are the UR5's own default
# game (models/arms/ur5.toml); the paper's preset is Baxter's.
controllers:
  - !Nash {}
  - !InverseDynamicsPD
    matched: {}
  - !TeamLQR {}
  - !PDGravity {gains: matched}
  - !NashIntegral {}
labels: [Nash, InverseDynamicsPD (matched), TeamLQR, PDGravity (matched), NashIntegral]
base:
  arm: !Description {robot: ur5}
  plant:
    mass_scale: 1.1
    payload_kg: 0.5
