# Where the paper's law does the pick-and-place on the twin (issue 21): the contact
# pick-and-place twin of pick_and_place_twin.yaml with the paper's weights, every level
# the paper's experiment depends on varied within its published bound, or within an
# assumed one where nothing is published (README, "The paper's law on the twin").
# Run: baxter-nash campaign scenarios/paper_law_map.yaml   (48 runs, about 15 min)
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
samples: 48                # the latency stays at the SDK's 4 ms: its delay margin is 0.54 s
seed: 21
reseed: true
vary:
  - field: controller.alpha            # the paper leaves alpha open
    distribution: !LogUniform {low: 0.5, high: 10.0}
  - field: hardware.friction_scale     # 0 to Klampt's fit (10 times the twin's level):
    distribution: !Uniform {low: 0.0, high: 10.0}   # the published upper bound
  - field: hardware.gravity_model_error   # not published: 0 to 5 % (assumed)
    distribution: !Uniform {low: 0.0, high: 0.05}
  - field: plant.link_perturbation     # not published: 0 to 5 % (assumed)
    distribution: !Uniform {low: 0.0, high: 0.05}
map: [hardware.friction_scale, hardware.gravity_model_error]
tolerance_rad: 0.0087
