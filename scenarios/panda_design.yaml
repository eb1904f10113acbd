# NashIntegral designed for an uncertainty box on example-robot-data's Franka Panda
# (`pip install '.[arms]'`), as scenarios/design.yaml does for Baxter:
#   baxter-nash design --config scenarios/panda_design.yaml --out outputs/panda_design
# The box is the Panda campaign's (scenarios/panda_robustness.yaml); the twin is a 1 kHz
# torque loop with a 1 ms latency, a 40 Hz torque lag and the robot's own gravity
# compensation 1 % off (libfranka's torque commands are gravity-compensated by the robot),
# saturating at the effort limits. Friction, play and sensor levels of a Panda are not
# modelled here (no published figures in the project's references).
design:
  mass_scale: [0.8, 1.2]
  payload_kg: [0.0, 1.0]
  link_perturbation: 0.05
  game: {}                      # the Panda's own default game
  goals:
    final_error_rad: 1.0e-4
    rms_after_settling_rad: 0.00436
    torque_fraction: 0.9
    delay_margin_factor: 2.0
  samples: 4
  seed: 22
  twin:
    control_rate_hz: 1000.0
    command_latency_s: 0.001
    gravity_compensation: robot
    gravity_model: calibrated
    gravity_model_error: 0.01
    saturation: true
    torque_bandwidth_hz: 40.0
base:
  arm: !Description {robot: panda}
  duration: 24.0
  plant_config:
    time_step: 0.001
    discrete_contact_approximation: lagged
