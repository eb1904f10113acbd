# A scenario for `baxter-nash run --config scenarios/example.yaml`.
# Every field is optional; absent ones keep their defaults (see README).
preset: default          # paper | default
alpha: 1.0
n_players: 2             # 2, or 3 with preset default
horizon: infinite        # infinite | finite
seed: 7
initial_error: 0.05      # rad, q(0) = q_des(0) + initial_error * U(0,1)^7
duration: 24.0           # s
trajectory_duration: 20.0
integrator: runge_kutta5
accuracy: 1.0e-10
max_step: 0.05
log_period: 0.01
saturate: false
plant:                   # the simulated arm
  mass_scale: 1.0
  payload_kg: 0.0
controller:              # the controller's model of it
  mass_scale: 1.0
  payload_kg: 0.0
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
