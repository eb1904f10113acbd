# The Nash design that holds (NashIntegral) on another arm: example-robot-data's ur5
# (`pip install '.[arms]'`), on an arm heavier or lighter than the controller's model
# and carrying an unknown payload, beside the paper's law on that arm's own default game
# (its per-joint weights in models/arms/ur5.toml). 2 controllers x 40 samples:
#   baxter-nash campaign scenarios/ur5_robustness.yaml --out outputs/ur5_robustness
base:
  arm: !Description {robot: ur5}
  duration: 24.0
controllers:
  - !Nash {}
  - !NashIntegral {}
labels: [Nash, NashIntegral]
samples: 40
seed: 2020                # the draws of sample s come from (2020, s), for both controllers
reseed: true              # and each sample its own initial error
vary:
  - field: plant.mass_scale          # every link's mass and inertia times this
    distribution: !Uniform {low: 0.8, high: 1.2}
  - field: plant.payload_kg          # an unknown payload at the tool frame
    distribution: !Uniform {low: 0.0, high: 1.0}
map: [plant.mass_scale, plant.payload_kg]
tolerance_rad: 0.0087     # 0.5 deg: the Rethink SDK's joint position tolerance
