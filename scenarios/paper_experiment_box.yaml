# The paper's law on the experiment-consistent twin (paper_experiment_twin.yaml) beside its
# point: alpha and the two levels set from the experimental outcome drawn over a box about
# them, the link errors and every random source reseeded (README, "The paper's law on the
# twin").
# Run: baxter-nash campaign scenarios/paper_experiment_box.yaml   (24 runs, about 3 min)
base: paper_experiment_twin.yaml
controllers:
  - !Nash {preset: paper, alpha: 8.0}
labels: [Nash (paper)]
samples: 24
seed: 23
reseed: true
vary:
  - field: controller.alpha            # 6.5 to 10 about its 8
    distribution: !Uniform {low: 6.5, high: 10.0}
  - field: hardware.friction_scale     # none to twice its 0.03 of the twin's levels
    distribution: !Uniform {low: 0.0, high: 0.06}   # (0.3 % of the fit)
  - field: hardware.gravity_model_error   # none to twice its 0.1 %
    distribution: !Uniform {low: 0.0, high: 0.002}
  - field: plant.link_perturbation     # not published: 0 to 5 % (assumed)
    distribution: !Uniform {low: 0.0, high: 0.05}
map: [hardware.friction_scale, hardware.gravity_model_error]
tolerance_rad: 0.0087
