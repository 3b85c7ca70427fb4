# Training configuration of the stair-climbing actor. Every key is described (type, help, check)
# in ascento_train/ascento_train/config.py; unknown keys and bad values fail at startup naming
# the key. Ablation overlays: ablation_no_bool.yaml, ablation_no_privileged.yaml.
name: ascento_stairs
sim:
  control_period_s: 0.02      # policy at 50 Hz
  physics_timestep_s: 0.002   # = robot model timestep -> decimation 10
  physics_threads: 2
  backend: mujoco_rollout
terrain:
  columns: [stairs, stairs, slope, obstacles, pyramid, rough_pyramid]
  num_levels: 12
  stairs_kinds: [stairs]
  start_level_max: 0
  height_grid_resolution_m: 0.02
task:
  episode_length_s: 6.0
  reward_window_s: 2.0
  success_radius_m: 0.2
  demote_radius_m: 0.5
  hold_position_fraction: 0.1
  spawn_distance_to_step_m: [0.3, 1.0]
  spawn_yaw_noise_rad: 0.1
  goal_radius_m: 1.0
  goal_beyond_top_edge_m: [0.3, 0.8]
  max_tilt_rad: 1.05
  min_base_height_m: 0.15
  low_base_support_reach_m: 0.25
rewards:
  position: 10.0
  position_precise: 0.0
  position_precise_sigma_m: 0.25
  pos_bias: 1.0
  pos_bias_switch_fraction: 0.5
  pos_bias_running_mean_episodes: 200
  stall: 1.0
  stall_speed_m_s: 0.1
  near_goal_m: 0.5
  face_goal: 0.1
  upright: -2.0
  base_height: -20.0
  action_rate: -0.01
  joint_acceleration: -2.5e-7
  joint_velocity: -1.0e-4
  torque: -1.0e-4
  wheel_speed: -1.0e-4
  yaw_rate: -0.05           # beyond the paper: actors up to v9 spun in place at ~14 rad/s
  yaw_rate_free_rad_s: 0.0  # 0: the cost is on the whole yaw rate (overlay yaw_turn_free.yaml)
  heading_near_goal: 0.1    # beyond the paper: the goal heading within near_goal_m (as #4's 0.1)
  termination: -10.0
randomization:
  friction_range: [0.4, 1.0]
  push_interval_s: 3.0
  push_max_speed_m_s: 0.5
  delay_probability: 0.5
  added_base_mass_kg: [-1.0, 2.0]
  motor_strength_range: [0.9, 1.1]
  pd_gain_range: [0.9, 1.1]
  observation_noise_level: 1.0
actions:
  leg_scale_rad: 0.5
  wheel_scale_rad_s: 10.0
  clip: 3.0
ablation:
  no_bool: false
  no_privileged: false
critic_inputs:
  time_left: false
ppo:
  num_envs: 512
  num_steps_per_env: 24
  actor_hidden_dims: [256, 128, 64]
  critic_hidden_dims: [256, 128, 64]
  activation: elu
  init_noise_std: 0.5
  learning_rate: 1.0e-3
  num_learning_epochs: 5
  num_mini_batches: 4
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.005
  value_loss_coef: 1.0
  desired_kl: 0.01
  max_grad_norm: 1.0
run:
  seed: 1
  max_iterations: 1500
  save_interval_s: 180.0
  snapshot_every_iterations: 200
  torch_threads: 1
  learn_torch_threads: 2
