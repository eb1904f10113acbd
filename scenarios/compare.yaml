# Controllers compared: `baxter-nash compare --config scenarios/compare.yaml --out DIR`.
# A base scenario (every scenario field may appear in it) and the controllers to run on
# it, on the ideal arm and, because of the base's hardware section, on the twin (as in
# scenarios/baxter_twin.yaml).
controllers:
  - !Nash {preset: paper}
  - !InverseDynamicsPD
    matched: {preset: paper}
  - !TeamLQR
    game: {preset: paper}
  - !PDGravity {gains: rethink}
  - !PDGravity {gains: matched}
  - !NashIntegral {}            # the design for the default box (scenarios/design.yaml)
labels: [Nash (paper), InverseDynamicsPD (matched), TeamLQR, PDGravity (Rethink),
         PDGravity (matched), NashIntegral]
base:
  hardware:
    control_rate_hz: 1000.0
    command_latency_s: 0.004
    gravity_compensation: robot
    gravity_model: calibrated
    gravity_model_error: 0.02
    saturation: true
    torque_bandwidth_hz: 20.0
    coulomb_friction_nm: [0.017, 0.203, 0.437, 0.0, 0.210, 0.159, 0.005]
    friction_smoothing_rad_s: 0.01
    backlash_rad: [0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017]
    sensor_rate_hz: 1000.0
    encoder_ticks: 16384
    position_noise_rad: 0.0002
    velocity_filter_hz: 40.0
  plant:
    link_perturbation: 0.05
  plant_config:
    time_step: 0.001
    discrete_contact_approximation: lagged
