# Policy node configuration (schema: ascento_policy/settings.py; `ascento policy --help-config`
# lists every key). Unknown keys, wrong types and bad values fail at startup naming the key.
policy:
  model_path: ""            # actor file (TorchScript .pt or ONNX .onnx), relative to models/
  metadata_path: ""         # '' = metadata.json beside the model
  mode: normal              # normal | shadow (never commands; publishes policy/shadow_joint_commands)
  joint_velocity_source: contract   # contract | finite_difference | measured
  heading_hold: true        # at rest, hold the yaw the sticks came to rest at (training's hold goal)
  auto_start: false         # true: STAND_UP as soon as sensors are fresh (sim, benchmarks)
  warmup_inferences: 20
  diagnostics_period_s: 1.0
  realtime_thread_priority: 0       # SCHED_FIFO priority of the process, 0 = default scheduler
  realtime_cpu_latency_us: -1       # PM QoS request while running (0 = idle CPUs poll; -1 = leave)
  realtime_guard_s: 0.002           # no callbacks this long before each deadline
  realtime_prewarm_lead_s: 0.001    # rehearse the tick this long before each deadline (0 = off)
  imu:
    mounting_rotation_wxyz: [1.0, 0.0, 0.0, 0.0]   # imu_link in base_link
    orientation_fallback: accelerometer            # accelerometer | refuse
  safety:
    stale_after_periods: 3.0
    tilt_limit_rad: 0.9
    stand_up_time_s: 2.0
    teleop_hold_after_s: 0.5
    teleop_stop_after_s: 2.0
    controlled_stop_time_s: 1.5
    max_yaw_rate_rad_s: 8.0      # spin watchdog (0 = off); actors up to v9 spin at ~14 rad/s
    max_yaw_rate_time_s: 0.5
