# The pick-and-place with contact on the experimental twin (README, "The main job"):
# the default NashIntegral, designed for the default uncertainty box (scenarios/design.yaml),
# which tracks within Baxter's 0.5 deg on the twin; the paper's Nash law on this scenario
# closes the fingers beside the block.
# Run: baxter-nash run --config scenarios/pick_and_place_twin.yaml --out outputs/pick_and_place_twin
controller: !NashIntegral {}   # the default box's design (baxter-nash design)
world: !Contact
  grasp:
    finger_force_n: 15.0
    payload_known: true
    dwell_s: 1.0
plant:
  link_perturbation: 0.05     # ASSUMPTION, as in baxter_twin.yaml
plant_config:
  time_step: 0.001
  discrete_contact_approximation: lagged
  contact_model: point
hardware:
  # Torque interface (Rethink SDK): 1 kHz torque loop, 3.6 ms command chain
  # (1.6 ms ROS + 1 ms motor controller + 1 ms joint board) rounded up to the 1 ms tick.
  control_rate_hz: 1000.0
  command_latency_s: 0.004
  gravity_compensation: robot       # Baxter's default: the robot adds g(q)
  gravity_model: calibrated         # calibrated on the robot itself
  gravity_model_error: 0.02         # ASSUMPTION: 2 % residual error of that model
  saturation: true                  # effort limits 50/100/50/50/15/15/15 N m
  # Actuators: series-elastic torque tracking, friction, backlash.
  torque_bandwidth_hz: 20.0         # ASSUMPTION: not published
  # Coulomb friction: Klampt's fit of the left arm (0.17, 2.03, 4.37, 0, 2.10, 1.59,
  # 0.05 N m) at 10 %, ASSUMED the residual after the robot's own hysteresis model.
  coulomb_friction_nm: [0.017, 0.203, 0.437, 0.0, 0.210, 0.159, 0.005]
  viscous_friction_nms: []          # beyond the URDF's 0.7, which both models have
  friction_smoothing_rad_s: 0.01
  backlash_rad: [0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017]  # ASSUMPTION: 0.1 deg
  # Sensing: joint states at the SDK's reliable maximum, 1 ms read.
  sensor_rate_hz: 1000.0
  sensor_latency_s: 0.0
  encoder_ticks: 16384              # ASSUMPTION: 14-bit absolute encoders
  position_noise_rad: 0.0002        # ASSUMPTION: about one encoder tick
  velocity_filter_hz: 40.0          # ASSUMPTION
