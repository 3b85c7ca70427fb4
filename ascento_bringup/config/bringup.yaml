# Bring-up and the full-stack demo (ascento_bringup). Schema and help texts:
# ascento_bringup/settings.py (`ascento demo --help-config`). Override keys with
# `ascento demo --set demo.hold_s=2` / `ascento bringup sim --bringup-set supervisor.stop_pause_s=0.5`.
bringup:
  supervisor:
    sigint_timeout_s: 5.0       # SIGINT -> this long -> SIGTERM
    sigterm_timeout_s: 3.0      # SIGTERM -> this long -> SIGKILL
    stop_pause_s: 0.3           # between ranks: > the motor side's command timeout (0.1 s)
  demo:
    seed: 0
    step_height_m: 0.14         # terrain.kind=step, the paper's first Ascento column
    step_x_m: 0.0               # riser at world x = 0, ascending along +x
    spawn_x_m: -0.6             # 0.6 m in front of the riser
    goal_x_m: 0.5               # 0.5 m past the edge, on top
    goal_y_m: 0.0
    goal_yaw_rad: 0.0           # face up the step
    height_command_m: null      # null = the robot model's default base height
    policy_stand_up_time_s: 0.02  # spawned upright in the default pose: balance from period 1
    hold_s: 2.0                 # hold position first
    hold_stair_mode: false      # stair mode goes on with the goal on top
    climb_s: 10.0               # then the goal on top, stair mode on
    heartbeat_rate_hz: 20.0
    reach_radius_m: 0.2
    settle_s: 1.0
    table_period_s: 0.5
    fall_tilt_rad: 1.05
    fall_min_height_m: 0.15
    fall_support_reach_m: 0.25
    end_on_fall: true
    fall_linger_s: 1.0
    wall_timeout_s: 300.0
    start_wait_s: 120.0
