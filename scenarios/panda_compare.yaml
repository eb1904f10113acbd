# Controllers compared on example-robot-data's Franka Panda (`pip install '.[arms]'`):
#   baxter-nash compare --config scenarios/panda_compare.yaml --out outputs/panda_compare
# Each controller on the ideal arm exactly modelled and on the ideal arm 10 % heavier than
# its model with 0.5 kg it does not know about. The games are the Panda's own default
# game (models/arms/panda.toml); the paper's preset is Baxter's.
controllers:
  - !Nash {}
  - !InverseDynamicsPD
    matched: {}
  - !TeamLQR {}
  - !PDGravity {gains: matched}
  - !NashIntegral {}
labels: [Nash, InverseDynamicsPD (matched), TeamLQR, PDGravity (matched), NashIntegral]
base:
  arm: !Description {robot: panda}
  plant:
    mass_scale: 1.1
    payload_kg: 0.5
