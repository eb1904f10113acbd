# Model-error robustness: the paper's Nash controller against the Nash design that holds
# (NashIntegral, the paper's game with the integral of the error as a third state per
# joint), on an arm heavier or lighter than the controller's model and carrying an
# unknown payload. 2 controllers x 150 samples = 300 runs (about 8 minutes on 2 cores):
#   baxter-nash campaign scenarios/robustness.yaml --out outputs/robustness
base:
  controller: !Nash {preset: paper}
  duration: 24.0
controllers:
  - !Nash {preset: paper}
  - !NashIntegral {}              # the design for this box (scenarios/design.yaml)
labels: [Nash (paper), NashIntegral]
samples: 150
seed: 2020                # the draws of sample s come from (2020, s), for both controllers
reseed: true              # and each sample its own initial error
vary:
  - field: plant.mass_scale          # every link's mass and inertia times this
    distribution: !Uniform {low: 0.8, high: 1.25}
  - field: plant.payload_kg          # an unknown payload at the gripper
    distribution: !Uniform {low: 0.0, high: 2.0}
map: [plant.mass_scale, plant.payload_kg]
tolerance_rad: 0.0087     # 0.5 deg: the Rethink SDK's joint position tolerance
