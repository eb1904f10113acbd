# What would let the paper's law do the pick-and-place on the twin: the command latency and
# the actuators' torque lag, with every unpublished level near its most favourable (friction
# at most 1 % of Klampt's fit, the gravity model right to 0.25 %, no sensor noise, no play).
# The latency axis runs from none to the SDK's published 4 ms chain (README, "The paper's law
# on the twin").
# Run: baxter-nash campaign scenarios/paper_law_latency.yaml   (32 runs, about 15 min)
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
    gravity_model_error: 0.0
    saturation: true
    torque_bandwidth_hz: 20.0
    coulomb_friction_nm: [0.017, 0.203, 0.437, 0.0, 0.210, 0.159, 0.005]
    friction_smoothing_rad_s: 0.01
    sensor_rate_hz: 1000.0
    encoder_ticks: 16384
    velocity_filter_hz: 40.0
controllers:
  - !Nash {preset: paper}
labels: [Nash (paper)]
samples: 4
seed: 21
reseed: true
vary:
  - field: hardware.command_latency_s  # none to the SDK's published chain (whole ticks)
    values: [0.0, 0.001, 0.002, 0.004]
  - field: hardware.torque_bandwidth_hz  # 0: an ideal torque loop; 20 Hz: the twin's
    values: [0.0, 20.0]
  - field: controller.alpha            # the paper leaves alpha open
    distribution: !LogUniform {low: 3.0, high: 10.0}
  - field: hardware.friction_scale     # 0 to a tenth of the twin's level
    distribution: !Uniform {low: 0.0, high: 0.1}
  - field: hardware.gravity_model_error   # 0 to 0.25 %
    distribution: !Uniform {low: 0.0, high: 0.0025}
  - field: plant.link_perturbation     # not published: 0 to 5 % (assumed)
    distribution: !Uniform {low: 0.0, high: 0.05}
map: [hardware.command_latency_s, controller.alpha]
tolerance_rad: 0.0087
