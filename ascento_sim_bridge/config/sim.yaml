# Simulated Ascento (ascento_sim_bridge). Schema and help texts: ascento_sim_bridge/config.py
# (`ascento sim --help-config`). Override single keys with `ascento sim --set key=value`.
sim:
  clock_mode: realtime          # realtime | lockstep
  seed: 0
  sensor_rate_hz: 250.0         # imu + joint_states; a whole number of 2 ms physics steps
  control_rate_hz: 50.0         # the policy period (lockstep waits once per period)
  ground_truth_rate_hz: 50.0
  diagnostics_period_s: 1.0
  command_timeout_s: 0.1        # no valid command for this long -> damping (latched)
  lockstep_wait_timeout_s: 1.0  # wall time to wait for a period's command in lockstep
  lockstep_resend_after_s: 0.05 # re-send the period's last sample after this long without its command
  lockstep_start_wait_s: 30.0   # wall time to wait for a controller before the first period
  actuator_latency_s: 0.0       # command -> torque delay, whole physics steps
  cpu_latency_us: -1            # PM QoS request while running (0 = idle CPUs poll; -1 = leave)
  fixed_base: false
  friction: null                # null = the model's geom friction
  terrain:
    kind: flat
    params: {}
  spawn:
    x_m: 0.0
    y_m: 0.0
    yaw_rad: 0.0
    pitch_rad: 0.0
    roll_rad: 0.0
    clearance_m: 0.002
  pushes:
    enabled: false
    interval_min_s: 2.0
    interval_max_s: 3.0
    max_speed_m_s: 0.5
  imu:
    frame_id: imu_link
    gyro_noise_std_rad_s: 0.0
    accel_noise_std_m_s2: 0.0
    orientation_noise_std_rad: 0.0
    gyro_bias_rad_s: [0.0, 0.0, 0.0]
    accel_bias_m_s2: [0.0, 0.0, 0.0]
    gyro_bias_random_std_rad_s: 0.0
    accel_bias_random_std_m_s2: 0.0
    orientation_covariance_diag: [1.0e-4, 1.0e-4, 1.0e-4]
    angular_velocity_covariance_diag: [1.0e-5, 1.0e-5, 1.0e-5]
    linear_acceleration_covariance_diag: [1.0e-3, 1.0e-3, 1.0e-3]
