# A scenario for `baxter-nash run --config scenarios/example.yaml`.
# Every field is optional; absent ones keep their defaults. `baxter-nash schema` prints
# every field of a scenario with its default.
arm: !Baxter {}          # or !Description {robot: panda} (or ur5; pip install '.[arms]'), or !Urdf {...}
controller: !Nash        # or !InverseDynamicsPD (kp, kd per joint, or matched: {preset: ...})
  preset: default        # paper | default (unset: paper on Baxter, default on other arms)
  alpha: 1.0             # alpha = alpha I (eq. (3)), rad/s
  n_players: 2           # 2, or 3 with preset default
  horizon: infinite      # infinite (constant K_i) | finite (K_i(t) from the DREs)
  tolerance: 1.0e-12     # coupled-Riccati relative residual
  max_iterations: 100
  # Custom two-player weights in the paper's block form (15) replace the preset's.
  # Uncomment to use; these values are the paper's (Q indefinite, hence allow_indefinite).
  # weights:
  #   q11: [7, 9, 7, 10, 5, 8, 5]
  #   q12: [6, 6, 6, 6, 6, 6, 6]
  #   q22: [3.5, 4.5, 3.5, 5, 2.5, 4, 2.5]
  #   l11: [7, 9, 70, 15, 25, 80, 25]
  #   l12: [2, 2, 2, 2, 2, 2, 2]
  #   l22: [3.5, 4.5, 35, 7.5, 12.5, 40, 12.5]
  #   r11: 10.0
  #   r12: 1.0
  #   r21: 1.0
  #   r22: 7.5
  #   allow_indefinite: true
world: !Welded {}        # or !Contact {grasp: {finger_force_n: 15.0, payload_known: true, ...}}
hardware: {}             # every effect off: the ideal arm (see scenarios/baxter_twin.yaml)
seed: 7
initial_error: 0.05      # rad, q(0) = q_des(0) + initial_error * U(0,1)^7
duration: 24.0           # s
trajectory_duration: 20.0
log_period: 0.01         # s
plant:                   # the simulated arm
  mass_scale: 1.0
  payload_kg: 0.0
controller_model:        # the controller's model of it
  mass_scale: 1.0
  payload_kg: 0.0
simulator_config:        # Drake's SimulatorConfig
  integration_scheme: runge_kutta5
  max_step_size: 0.05
  accuracy: 1.0e-10
