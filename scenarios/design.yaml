# NashIntegral designed for an uncertainty box (README, "A design for a box"):
#   baxter-nash design --config scenarios/design.yaml --out outputs/design
# The design model at every corner of the box (the exact arm too) is the integral-
# augmented error system linearised along the task on that corner's true arm under the
# law on the nominal model, input-gain error included, with the twin's friction and
# gravity residual as disturbances and its lag, filter and latency in the delay margin
# (analysis.box_design). The default `!NashIntegral {}` is this file's design.
design:
  mass_scale: [0.8, 1.25]       # every link's mass and inertia times this
  payload_kg: [0.0, 2.0]        # an unknown payload at the gripper
  link_perturbation: 0.05       # the twin's, and the seeded sample's
  game: {preset: paper}         # the players' Q and R before the design scales R
  goals:
    final_error_rad: 1.0e-4           # ideal arm, every corner, at the run's end
    rms_after_settling_rad: 0.00436   # half of the SDK's 0.5 deg, every joint, with friction
    torque_fraction: 0.9              # of every effort limit
    delay_margin_factor: 2.0          # largest stable command latency >= 2 x the twin's
  samples: 4                    # seeded draws inside the box, simulated besides the corners
  seed: 22
  twin:                         # the twin of scenarios/baxter_twin.yaml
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
base:                           # where the design is simulated: the pick-and-place task
  duration: 24.0
  plant_config:
    time_step: 0.001
    discrete_contact_approximation: lagged
