# The corner of paper_law_map.yaml where the paper's law can do the pick-and-place on the twin:
# friction up to half the twin's level and a gravity-model error up to 0.5 %, every
# other level as in paper_law_map.yaml (README, "The paper's law on the twin").
# Run: baxter-nash campaign scenarios/paper_law_corner.yaml   (32 runs, about 10 min)
base:
  controller: !Nash {preset: paper}
  duration: 24.0
  world: !Contact
    grasp: {finger_force_n: 15.0, payload_known: true, dwell_s: 1.0}
  plant: {link_perturbation: 0.05}
  plant_config:
    time_step: 0.001
    discrete_contact_approximation: lagged
    contact_model: point
  hardware:
    control_rate_hz: 1000.0
    command_latency_s: 0.004
    gravity_compensation: robot
    gravity_model: calibrated
    gravity_model_error: 0.02
    saturation: true
    torque_bandwidth_hz: 20.0
    coulomb_friction_nm: [0.017, 0.203, 0.437, 0.0, 0.210, 0.159, 0.005]
    friction_smoothing_rad_s: 0.05   # smoother than the twin's 0.01: W2 at Klampt's full
                                     # level needs it at a 1 ms step
    backlash_rad: [0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017]
    sensor_rate_hz: 1000.0
    encoder_ticks: 16384
    position_noise_rad: 0.0002
    velocity_filter_hz: 40.0
controllers:
  - !Nash {preset: paper}
labels: [Nash (paper)]
samples: 32
seed: 22
reseed: true
vary:
  - field: controller.alpha            # the paper leaves alpha open
    distribution: !LogUniform {low: 0.5, high: 10.0}
  - field: hardware.friction_scale     # 0 to half the twin's level
    distribution: !Uniform {low: 0.0, high: 0.5}
  - field: hardware.gravity_model_error   # 0 to 0.5 %
    distribution: !Uniform {low: 0.0, high: 0.005}
  - field: plant.link_perturbation     # not published: 0 to 5 % (assumed)
    distribution: !Uniform {low: 0.0, high: 0.05}
map: [hardware.friction_scale, hardware.gravity_model_error]
tolerance_rad: 0.0087
