# The controller against a robot in wall-clock time, over Drake's LCM (README, "Against a
# robot"): the twin of scenarios/baxter_twin.yaml as the robot, at 500 Hz (the rate this
# 2-core machine holds; Baxter's SDK: 100 Hz by default, up to 800 Hz reliably), and the
# gentle NashIntegral of the single-point design as the controller (a stiffer one's start
# passes E0's speed limit with the two processes' latency: README).
#   baxter-nash robot --config scenarios/realtime.yaml      (first, in one terminal)
#   baxter-nash drive --config scenarios/realtime.yaml      (then, in another)
controller: !NashIntegral      # the single-point design of the first NashIntegral (README)
  game: {preset: paper}
  cancel_damping: false
  r_scale: [0.01]
  integral_weight: [3000.0]
hardware:
  control_rate_hz: 500.0
  command_latency_s: 0.004
  gravity_compensation: robot
  gravity_model: calibrated
  gravity_model_error: 0.02
  saturation: true
  torque_bandwidth_hz: 20.0
  coulomb_friction_nm: [0.017, 0.203, 0.437, 0.0, 0.210, 0.159, 0.005]
  friction_smoothing_rad_s: 0.01
  backlash_rad: [0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017]
  sensor_rate_hz: 500.0
  encoder_ticks: 16384
  position_noise_rad: 0.0002
  velocity_filter_hz: 40.0
plant:
  link_perturbation: 0.05
plant_config:
  time_step: 0.002
  discrete_contact_approximation: lagged
robot_interface:
  lcm_url: "udpm://239.241.129.92:20185?ttl=0"   # ttl=0: the multicast stays on this host
  command_timeout_s: 0.2          # Baxter: 0.2 s without a command and it holds
  suppress_timeout_s: 0.2         # Baxter: suppress messages faster than 5 Hz
  hold_bandwidth_hz: 2.0          # ASSUMPTION: the stiffness of Baxter's position hold
  state_timeout_s: 0.02           # the drive's watchdog
  joint_limit_margin_rad: 0.01
  speed_limit_scale: 1.0          # the joints' own speed limits
  torque_rate_limit_nm_s: 20000.0
