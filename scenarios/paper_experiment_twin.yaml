# The contact pick-and-place twin consistent with the paper's one real experiment (issue 21):
# pick_and_place_twin.yaml's world and hardware, the paper's law, and the levels that no
# published figure fixes set where the paper's experimental outcome puts them (its law did
# the pick-and-place on the real Baxter). README, "The paper's law on the twin", says which
# level comes from where and how sensitive the verdict is to each.
# Run: baxter-nash run --config scenarios/paper_experiment_twin.yaml --out outputs/paper_experiment_twin
# Around it: baxter-nash campaign scenarios/paper_experiment_box.yaml
controller: !Nash {preset: paper, alpha: 8.0}   # OUTCOME: alpha, open in the paper; the maps'
                                                # runs that do the task have 6 or more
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
  # PUBLISHED: the Rethink SDK's 1 kHz torque loop and its 3.6 ms command chain (1.6 ms ROS
  # + 1 ms motor controller + 1 ms joint board), rounded up to the 1 ms tick.
  control_rate_hz: 1000.0
  command_latency_s: 0.004
  gravity_compensation: robot       # PUBLISHED: Baxter's default, the robot adds g(q)
  gravity_model: calibrated
  gravity_model_error: 0.001        # OUTCOME: the task is done with the model right to
                                    # 0.2 % (paper_experiment_box.yaml)
  saturation: true                  # PUBLISHED: effort limits 50/100/50/50/15/15/15 N m
  torque_bandwidth_hz: 20.0         # ASSUMPTION: not published
  # OUTCOME: Coulomb friction at 0.3 % of Klampt's fit of the left arm (0.17, 2.03, 4.37, 0,
  # 2.10, 1.59, 0.05 N m), the residual a torque loop on the springs leaves (the fit, from
  # position-servo data, bounds it from above): the twin's levels (10 % of the fit, as in
  # baxter_twin.yaml) times friction_scale 0.03, so that friction_scale means one thing in
  # every campaign. The maps' runs that do the task have at most 0.067 of the twin's levels,
  # and with alpha of 6 or more none fails below 0.136.
  coulomb_friction_nm: [0.017, 0.203, 0.437, 0.0, 0.210, 0.159, 0.005]
  friction_scale: 0.03
  viscous_friction_nms: []          # beyond the URDF's 0.7, which both models have
  friction_smoothing_rad_s: 0.01
  backlash_rad: [0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017, 0.0017]  # ASSUMPTION: 0.1 deg
  sensor_rate_hz: 1000.0            # PUBLISHED: joint states over the 1 kHz motor loop
  sensor_latency_s: 0.0
  encoder_ticks: 16384              # ASSUMPTION: 14-bit absolute encoders
  position_noise_rad: 0.0002        # ASSUMPTION: about one encoder tick
  velocity_filter_hz: 40.0          # ASSUMPTION
