"""Training configuration schema (``config/train.yaml`` + ablation overlays), validated at startup.

Every key is typed and described here; ``ascento_core.config`` rejects unknown keys, wrong types
and failed checks naming the dotted key, before any physics is built.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

from ascento_core.config import (ConfigError, field, in_range, load_config, non_negative,
                                 non_positive, one_of, positive)
from ascento_core.config import deep_merge
from ascento_core.paths import config_file

import yaml


def _non_negative_list(values):
    bad = [v for v in values if v < 0]
    return f"must all be >= 0, got {bad}" if bad else None


def _range_pair(values):
    if len(values) != 2 or values[0] > values[1]:
        return f"must be [lo, hi] with lo <= hi, got {values}"
    return None


def _positive_range_pair(values):
    return _range_pair(values) or (None if values[0] > 0 else "lo must be > 0")


@dataclass
class SimConfig:
    control_period_s: float = field(0.02, "policy period (50 Hz in the paper)", positive)
    physics_timestep_s: float = field(0.002, "MuJoCo timestep; must equal the robot model's "
                                      "option timestep", positive)
    physics_threads: int = field(2, "threads of the MuJoCo rollout pool", positive)
    backend: str = field("mujoco_rollout", "physics backend (GPU backends implement the same "
                         "PhysicsBackend interface)", one_of("mujoco_rollout"))

    @property
    def decimation(self) -> int:
        return int(round(self.control_period_s / self.physics_timestep_s))

    def validate(self):
        ratio = self.control_period_s / self.physics_timestep_s
        if abs(ratio - round(ratio)) > 1e-6:
            return (f"control_period_s: {self.control_period_s} is not a multiple of "
                    f"physics_timestep_s {self.physics_timestep_s}")
        return None


@dataclass
class TerrainConfig:
    columns: list[str] = field(["stairs", "stairs", "slope", "obstacles", "pyramid",
                                "rough_pyramid"], "curriculum columns (terrain kinds), the paper's "
                               "six; a kind the terrain module does not know fails at startup")
    num_levels: int = field(12, "curriculum rows of rising difficulty", positive)
    stairs_kinds: list[str] = field(["stairs"], "kinds whose terrain boolean (stair mode) is 1")
    start_level_max: int = field(0, "envs start at a random level in [0, start_level_max]",
                                 non_negative)
    step_heights_m: list[float] = field([], "single-step heights for eval/explicit use, m",
                                        _non_negative_list)
    height_grid_resolution_m: float = field(0.02, "resolution of the cached terrain height "
                                            "map used for scans and base height", positive)
    stairs_single_step_rows: int = field(0, "rows of a stairs column that are one step (the "
                                         "rest are flights); 0 = half the rows, the paper's "
                                         "split; more rows = finer height increments",
                                         non_negative)
    column_env_weights: list[float] = field([], "share of the envs per column (same length as "
                                            "columns, normalised); [] = spread evenly (paper)",
                                            _non_negative_list)
    column_min_levels: list[int] = field([], "curriculum floor per column (same length as "
                                         "columns): an env of that column never goes below "
                                         "this level; [] = 0 everywhere (paper)",
                                         _non_negative_list)
    stairs_replay_fraction: float = field(
        0.0, "beyond the paper: this share of the training episodes of a stairs column's env "
        "is played at a level drawn uniformly below the env's own (down to its column's "
        "floor); such an episode does not move the curriculum. Keeps the low steps the "
        "curriculum has climbed past in the training distribution (0 = the paper)",
        in_range(0, 1))


@dataclass
class TaskConfig:
    episode_length_s: float = field(6.0, "T: episode length", positive)
    reward_window_s: float = field(2.0, "T_r: reward #1 is paid during the last T_r seconds",
                                   positive)
    success_radius_m: float = field(0.2, "success: base within this xy distance of the goal "
                                    "at the end", positive)
    demote_radius_m: float = field(0.5, "curriculum: one level down beyond this distance",
                                   positive)
    hold_position_fraction: float = field(0.1, "fraction of episodes whose goal is the spawn "
                                          "(goal direction (0, 0) = hold position)", in_range(0, 1))
    hold_heading_error_rad: list[float] = field(
        [0.0, 0.0], "hold-position episodes turn their goal heading away from the spawn "
        "heading by a magnitude drawn from this range, either sign, rad: the teleop yaw stick "
        "with the position stick at rest (heading error up to its max_heading_error_rad, 0.8) "
        "then means 'turn in place'; [0, 0] = the goal heading is the spawn heading",
        lambda v: _range_pair(v) or (None if 0.0 <= v[0] and v[1] <= math.pi
                                     else f"must lie within [0, pi], got {v}"))
    spawn_distance_to_step_m: list[float] = field([0.3, 1.0], "stairs: spawn this far before "
                                                  "the first step", _positive_range_pair)
    spawn_yaw_noise_rad: float = field(0.1, "stairs: spawn/goal yaw within +-this of facing "
                                       "the step", non_negative)
    stairs_spawn_yaw_wide_fraction: float = field(
        0.0, "fraction of the stairs episodes whose spawn yaw is turned away from facing the "
        "step by a magnitude drawn from stairs_spawn_yaw_wide_rad, either sign (the goal's "
        "heading keeps spawn_yaw_noise_rad): an operator's robot, or one that turned while it "
        "held, does not face the step within 0.1 rad (0 = the paper's spawn)", in_range(0, 1))
    stairs_spawn_yaw_wide_rad: list[float] = field(
        [0.1, 0.6], "magnitude range of the wide spawn yaw, rad",
        lambda v: _range_pair(v) or (None if 0.0 <= v[0] and v[1] <= math.pi
                                     else f"must lie within [0, pi], got {v}"))
    goal_radius_m: float = field(1.0, "other terrains: goal within this radius of the spawn",
                                 positive)
    goal_beyond_top_edge_m: list[float] = field([0.3, 0.8], "stairs: goal this far beyond the "
                                                "top edge", _positive_range_pair)
    stair_mode_on_other_terrains_fraction: float = field(
        0.0, "fraction of the episodes on non-stairs tiles whose stair mode is 1 (0 = the "
        "paper: 1 on the stairs columns only), so that stair mode left on over other terrain "
        "is in the training distribution", in_range(0, 1))
    hold_then_go_fraction: float = field(
        0.0, "fraction of the episodes that start with a hold phase (goal at the spawn, stair "
        "mode off, for a time drawn from hold_then_go_s) and then get their goal and stair mode "
        "and the full T: the order an operator gives commands in (hold, stair mode on, go), "
        "which the paper's episodes never show; 0 = the paper", in_range(0, 1))
    hold_then_go_s: list[float] = field([0.5, 2.0], "hold phase duration range of "
                                        "hold_then_go_fraction's episodes, s",
                                        _positive_range_pair)
    max_tilt_rad: float = field(1.05, "terminate when the base tilts more than this", positive)
    terminate_on_thigh_contact: bool = field(
        True, "a thigh touching anything ends the episode as a fall (false = legged_gym's "
        "standard rule, terminate on base contact only, with thigh contacts left to the "
        "rewards.thigh_contact penalty)")
    min_base_height_m: float = field(0.15, "terminate when the base origin is lower than this "
                                     "above the ground it stands over (see "
                                     "low_base_support_reach_m)", positive)
    low_base_support_reach_m: float = field(
        0.25, "the low-base check measures the base's height above the lowest terrain at the "
        "base origin and this far ahead, behind, left and right of it (heading frame), so that "
        "a base crossing a step edge at ride height, wheels still below, is not a fall; 0 = "
        "the terrain under the origin only (actors up to v5 were trained with 0)",
        non_negative)


@dataclass
class RewardConfig:
    position: float = field(10.0, "#1 r_position coefficient (paper 10.0)")
    position_precise: float = field(0.0, "beyond the paper: (1/T_r) exp(-(d/sigma)^2) in reward "
                                    "#1's window, coefficient = its best episode sum (0 = off)",
                                    non_negative)
    position_precise_sigma_m: float = field(0.25, "width sigma of position_precise's kernel, m",
                                            positive)
    pos_bias: float = field(1.0, "#2 r_pos_bias coefficient (paper 1.0)")
    pos_bias_switch_fraction: float = field(0.5, "#2 is turned off for good once the running "
                                            "mean of #1 per episode reaches this fraction of "
                                            "its best possible value", in_range(0, 1))
    pos_bias_running_mean_episodes: int = field(200, "episodes in #2's running mean", positive)
    pos_bias_per_column: bool = field(False, "beyond the paper: one #2 switch per curriculum "
                                      "column, each on its own episodes' running mean (false "
                                      "= the paper's one switch for all columns)")
    stall: float = field(1.0, "#3 r_stall coefficient (paper 1.0)")
    stall_speed_m_s: float = field(0.1, "#3 stall below this speed", positive)
    stall_on_progress: bool = field(False, "#3 measures the speed toward the goal (v . g/|g|) "
                                    "instead of |v| on stairs tiles: driving to and fro before "
                                    "a riser at 0.2 m/s stalls by this measure (beyond the "
                                    "paper, whose #3 is |v|; off = the paper's)")
    near_goal_m: float = field(0.5, "#3 and #4 apply beyond this distance to the goal", positive)
    face_goal: float = field(0.1, "#4 r_face_goal coefficient (paper 0.1)")
    # Shaping (legged_gym style), per second, negative = penalty
    upright: float = field(-2.0, "shaping: -|projected gravity xy|^2")
    base_height: float = field(-20.0, "shaping: -(base height - height command)^2, m^2")
    action_rate: float = field(-0.01, "shaping: -|a_t - a_{t-1}|^2")
    joint_acceleration: float = field(-2.5e-7, "shaping: -|qdd|^2 over all joints (rad/s^2)^2")
    joint_velocity: float = field(-1e-4, "shaping: -|qd legs|^2 (rad/s)^2")
    torque: float = field(-1e-4, "shaping: -|tau|^2 (Nm)^2")
    wheel_speed: float = field(-1e-4, "shaping: -|wheel speed|^2 (rad/s)^2")
    # Beyond the paper. Without these, every actor up to ascento_stairs_v9 learned to spin in
    # place at ~14 rad/s, holding or driving: nothing in rewards #1-#4 costs a yaw rate, and
    # the heading error observation earned nothing near the goal (docs/training.md).
    yaw_rate: float = field(0.0, "shaping: -(|base yaw rate| - yaw_rate_free_rad_s)^2 where "
                            "positive, (rad/s)^2 (0 = off)", non_positive)
    yaw_rate_free_rad_s: float = field(
        0.0, "yaw_rate costs only the part of |base yaw rate| beyond this, -(|w| - free)^2: a "
        "turn toward the goal up to this rate is free, a spin still costs (0 = the whole yaw "
        "rate, as up to 2026-12-18)", non_negative)
    heading_near_goal: float = field(0.0, "shaping: -|goal heading - base yaw| (rad) while "
                                     "within near_goal_m of the goal: the heading error "
                                     "observation's meaning (0 = off)", non_negative)
    hold_heading: float = field(0.0, "shaping: -|goal heading - base yaw| (rad) while told to "
                                "hold position (hold-position episodes, and hold-then-go "
                                "episodes before their go): the commanded heading is held "
                                "and turned to in place (0 = off)", non_negative)
    beside_goal: float = field(0.0, "shaping: -|sin(bearing of the goal in the heading "
                               "frame)| while beside_goal_inner_m < distance <= near_goal_m "
                               "(0 = off)", non_negative)
    beside_goal_inner_m: float = field(0.1, "beside_goal is free within this distance of the "
                                       "goal, m", positive)
    approach_speed: float = field(0.0, "shaping: -(|base xy speed| - approach_speed_per_s * "
                                  "distance to the goal)^2 where positive, (m/s)^2 (0 = off)",
                                  non_positive)
    approach_speed_per_s: float = field(2.0, "approach_speed's braking profile: the speed "
                                        "allowed per metre still to go, 1/s", positive)
    retreat: float = field(0.0, "shaping: coefficient per metre driven away from the goal "
                           "(speed component away from it, m/s, integrated) while farther than "
                           "near_goal_m: a run-up's price once #2 is off (0 = off)",
                           non_positive)
    retreat_stairs_only: bool = field(True, "pay retreat on stairs tiles only, where the "
                                      "run-ups are taken")
    termination: float = field(-10.0, "one-off on a fall (not on a time-out)")
    thigh_contact: float = field(0.0, "shaping: legged_gym's collision penalty, coefficient "
                                 "per second per thigh in contact (0 = off; meant for "
                                 "task.terminate_on_thigh_contact false)", non_positive)
    thigh_clearance: float = field(0.0, "shaping: coefficient per second per thigh whose "
                                   "clearance above the terrain (the thigh capsule's axis, "
                                   "less its radius, over the height map) is below "
                                   "thigh_clearance_margin_m, scaled 0 at the margin to 1 at "
                                   "contact (0 = off)", non_positive)
    thigh_clearance_margin_m: float = field(0.05, "thigh_clearance is free above this "
                                            "clearance, m", positive)
    thigh_clearance_stairs_only: bool = field(True, "pay thigh_clearance on stairs tiles only")
    thigh_clearance_potential: bool = field(False, "thigh_clearance as potential-based "
                                            "shaping: each step pays coefficient x the change "
                                            "of the thighs' summed shortfall (coefficient per "
                                            "unit of shortfall, not per second): an episode's "
                                            "undiscounted sum is its last shortfall minus its "
                                            "first, so a touch costs the coefficient once; "
                                            "under PPO's discount gamma a held shortfall s "
                                            "still costs (1 - gamma) x coefficient x s per "
                                            "step (false = per second of shortfall, which a "
                                            "fall ends early: runs/a66)")
    wheel_air_time: float = field(0.0, "shaping: legged_gym's feet air time for the wheels, "
                                  "coefficient per second of air time beyond the threshold, "
                                  "paid at touchdown (0 = off)", non_negative)
    wheel_air_time_threshold_s: float = field(0.1, "air time that earns nothing; shorter "
                                              "lifts (bounces) cost", non_negative)
    wheel_air_time_stairs_only: bool = field(True, "pay the air-time term on stairs tiles only "
                                             "(and farther than near_goal_m from the goal): "
                                             "a stepping reflex, not hopping on flat ground")
    wheel_contact_force_n: float = field(1.0, "a wheel is on the ground above this net contact "
                                         "force", positive)


# What training adds to the physics' randomization (friction, mass, motor strength, gains):
# uniform noise on the actor's observation, its one-step delay, pushes of the base. An
# evaluation may apply some of them (``ascento eval --disturbed``).
DISTURBANCES = ("noise", "delay", "pushes")


def ordered_disturbances(names) -> tuple[str, ...]:
    """``names`` as a tuple in ``DISTURBANCES``' order; an unknown name is refused."""
    given = set(names)
    unknown = sorted(given - set(DISTURBANCES))
    if unknown:
        raise ValueError(f"disturbances: unknown {unknown} (known: {', '.join(DISTURBANCES)})")
    return tuple(d for d in DISTURBANCES if d in given)


@dataclass
class RandomizationConfig:
    friction_range: list[float] = field([0.4, 1.0], "terrain and wheel sliding friction, uniform",
                                        _positive_range_pair)
    push_interval_s: float = field(3.0, "pushes at most this often", positive)
    push_max_speed_m_s: float = field(0.5, "push: base xy velocity change of norm U(0, this)",
                                      non_negative)
    delay_probability: float = field(0.5, "each step, the actor sees the previous step's "
                                     "observation with this probability (20 ms delay)",
                                     in_range(0, 1))
    added_base_mass_kg: list[float] = field([-1.0, 2.0], "added to the 10 kg base", _range_pair)
    motor_strength_range: list[float] = field([0.9, 1.1], "scales every motor torque limit",
                                              _positive_range_pair)
    pd_gain_range: list[float] = field([0.9, 1.1], "scales leg kp/kv", _positive_range_pair)
    observation_noise_level: float = field(1.0, "multiplies the contract's uniform noise "
                                           "amplitudes (actor only)", non_negative)
    undisturbed_episode_fraction: float = field(
        0.0, "beyond the paper: this share of the training episodes runs without the "
        "observation noise, the delay and the pushes, the clean condition the protocol "
        "measures (drawn per episode; 0 = every episode disturbed, the paper)", in_range(0, 1))


@dataclass
class ActionConfig:
    leg_scale_rad: float = field(0.5, "leg position target = default + scale * a", positive)
    wheel_scale_rad_s: float = field(10.0, "wheel velocity target = scale * a", positive)
    clip: float = field(3.0, "|a| clipped to this before use and feedback (counted)", positive)


@dataclass
class AblationConfig:
    no_bool: bool = field(False, "ablation 'no bool': stair mode always 0")
    no_privileged: bool = field(False, "ablation 'no privileged info': critic sees only the "
                                "(noise-free) actor observation")


@dataclass
class CriticInputsConfig:
    time_left: bool = field(
        False, "beyond the paper: append the time left in the episode, in units of "
        "task.episode_length_s (1 at the start, 0 at the end; above 1 during a hold-then-go's "
        "hold), to the privileged critic input. The task is finite-horizon with no bootstrap on "
        "time-outs and reward #1 pays only in the last T_r, so the value of a state depends on "
        "the time left; without it the critic must average over it")


@dataclass
class PPOConfig:
    num_envs: int = field(512, "parallel environments", positive)
    num_steps_per_env: int = field(24, "rollout length per iteration", positive)
    actor_hidden_dims: list[int] = field([256, 128, 64], "actor MLP")
    critic_hidden_dims: list[int] = field([256, 128, 64], "critic MLP")
    activation: str = field("elu", "MLP activation", one_of("elu", "relu", "tanh"))
    init_noise_std: float = field(0.5, "initial action std", positive)
    min_action_std: float = field(0.0, "lower bound of each action's std while sampling (0 = "
                                  "none, rsl_rl's default): a std that collapses on one action "
                                  "kills its exploration and makes the KL-adaptive learning rate "
                                  "fall to its floor for the whole network", non_negative)
    learning_rate: float = field(1e-3, "Adam learning rate (adaptive schedule)", positive)
    num_learning_epochs: int = field(5, "PPO epochs per iteration", positive)
    num_mini_batches: int = field(4, "PPO mini-batches", positive)
    clip_param: float = field(0.2, "PPO clip", positive)
    gamma: float = field(0.99, "discount", in_range(0, 1))
    lam: float = field(0.95, "GAE lambda", in_range(0, 1))
    entropy_coef: float = field(0.005, "entropy bonus", non_negative)
    value_loss_coef: float = field(1.0, "value loss weight", non_negative)
    desired_kl: float = field(0.01, "adaptive LR target KL", positive)
    max_grad_norm: float = field(1.0, "gradient clip", positive)


@dataclass
class RunConfig:
    seed: int = field(1, "seeds numpy, torch and the terrain generator")
    max_iterations: int = field(1500, "learning iterations", positive)
    save_interval_s: float = field(180.0, "checkpoint at most this often (and at the end)",
                                   positive)
    snapshot_every_iterations: int = field(
        0, "also keep the checkpoint of every N-th iteration as snapshots/checkpoint_<iter>.pt "
        "(0 = none): PPO's stairs success swings by 10-20 points between nearby iterations, so "
        "the shipped actor is picked by evaluating snapshots (`ascento select`)",
        non_negative)
    torch_threads: int = field(1, "torch intra-op threads while collecting (the physics "
                               "threads run then)", positive)
    learn_torch_threads: int = field(2, "torch intra-op threads during the PPO update (the "
                                     "physics threads are idle then)", positive)


@dataclass
class TrainConfig:
    name: str = field("ascento_stairs", "run / actor name")
    sim: SimConfig = field(SimConfig(), "physics")
    terrain: TerrainConfig = field(TerrainConfig(), "terrain curriculum")
    task: TaskConfig = field(TaskConfig(), "task")
    rewards: RewardConfig = field(RewardConfig(), "rewards")
    randomization: RandomizationConfig = field(RandomizationConfig(), "domain randomization")
    actions: ActionConfig = field(ActionConfig(), "action decoding")
    ablation: AblationConfig = field(AblationConfig(), "ablation switches")
    critic_inputs: CriticInputsConfig = field(CriticInputsConfig(), "privileged critic inputs "
                                              "beyond the paper's")
    ppo: PPOConfig = field(PPOConfig(), "PPO (rsl_rl)")
    run: RunConfig = field(RunConfig(), "run")

    def to_dict(self) -> dict:
        return asdict(self)


def default_config_path() -> Path:
    return config_file("ascento_train", "train.yaml")


def load_train_config(path: Path | None = None, overlays: list[Path] = (),
                      overrides: dict | None = None) -> TrainConfig:
    """train.yaml, then each overlay (deep-merged), then overrides; errors name the key."""
    path = Path(path) if path else default_config_path()
    return train_config_from_data(_read_yaml(path), overlays, overrides, source=str(path))


def train_config_from_data(data: dict, overlays: list[Path] = (), overrides: dict | None = None,
                           source: str = "") -> TrainConfig:
    """``data`` (a config mapping: train.yaml's, or a checkpoint's record), then each overlay,
    then overrides, validated and cross-checked against the robot model."""
    for overlay in overlays:
        data = deep_merge(data, _read_yaml(Path(overlay)))
    if overrides:
        data = deep_merge(data, overrides)
    config = load_config(TrainConfig, data, source=source)
    check_against_robot(config)
    return config


def _read_yaml(path: Path) -> dict:
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as error:
        raise ConfigError(f"{path}: cannot read: {error}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


def check_against_robot(config: TrainConfig) -> None:
    """Cross-checks against the robot model and the terrain module (before anything is built)."""
    from ascento_core.robot import load_robot
    from ascento_train.tiles import known_terrain_kinds

    robot = load_robot()
    if abs(config.sim.physics_timestep_s - robot.physics_timestep_s) > 1e-12:
        raise ConfigError(f"sim.physics_timestep_s: {config.sim.physics_timestep_s} differs from "
                          f"the robot model's timestep {robot.physics_timestep_s}")
    known = known_terrain_kinds()
    for index, kind in enumerate(config.terrain.columns):
        if kind not in known:
            raise ConfigError(f"terrain.columns[{index}]: unknown terrain '{kind}'; known: "
                              f"{sorted(known)}")
    if not config.terrain.columns:
        raise ConfigError("terrain.columns: needs at least one terrain kind")
    from ascento_train.curriculum import column_assignment, column_floors
    weights = config.terrain.column_env_weights
    if weights:
        try:  # the curriculum's own check, before any physics is built
            column_assignment(len(config.terrain.columns), len(config.terrain.columns), weights)
        except ValueError:
            raise ConfigError(f"terrain.column_env_weights: needs one weight >= 0 per column "
                              f"({len(config.terrain.columns)}) with a positive sum, got "
                              f"{weights}") from None
    floors = config.terrain.column_min_levels
    try:  # the curriculum's own check, as for the weights
        column_floors(floors, len(config.terrain.columns), config.terrain.num_levels)
    except ValueError:
        raise ConfigError(f"terrain.column_min_levels: needs one level in [0, terrain.num_levels "
                          f"- 1 = {config.terrain.num_levels - 1}] per column "
                          f"({len(config.terrain.columns)}), got {floors}") from None
    rows = config.terrain.stairs_single_step_rows
    if rows > config.terrain.num_levels:
        raise ConfigError(f"terrain.stairs_single_step_rows: {rows} must be 0 or in "
                          f"[1, terrain.num_levels = {config.terrain.num_levels}]")
    if config.terrain.start_level_max >= config.terrain.num_levels:
        raise ConfigError(f"terrain.start_level_max: {config.terrain.start_level_max} must be < "
                          f"terrain.num_levels {config.terrain.num_levels}")
    if config.task.reward_window_s > config.task.episode_length_s:
        raise ConfigError("task.reward_window_s: longer than task.episode_length_s")
    if config.critic_inputs.time_left and config.ablation.no_privileged:
        raise ConfigError("critic_inputs.time_left: a privileged critic input, but "
                          "ablation.no_privileged gives the critic the actor's observation only")
    if config.ppo.num_envs * config.ppo.num_steps_per_env < config.ppo.num_mini_batches:
        raise ConfigError("ppo.num_mini_batches: more mini-batches than samples")
