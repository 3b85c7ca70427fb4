"""The stair-climbing task on batched physics (rsl_rl ``VecEnv``): observations, rewards, resets,
curriculum and domain randomization in batched numpy; physics behind ``PhysicsBackend``.

The actor observation is built by ``ascento_core.observation.build_actor_observation`` (the
policy node's code path); ``observation_from_state`` gives the same vector for one MjData.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import torch
from tensordict import TensorDict

from ascento_core.contract import contract_for_robot
from ascento_core.math3d import (projected_gravity, quat_from_yaw, quat_multiply, quat_rotate,
                                 quat_rotate_inverse, wrap_angle, yaw_from_quat)
from ascento_core.observation import (ACTOR_TERMS, ActorObservationInputs, build_actor_observation,
                                      goal_direction, heading_error, observation_size)
from ascento_core.robot import load_robot
from ascento_core.terrain import support_height_m

from ascento_train import rewards as R
from ascento_train.config import DISTURBANCES, TrainConfig, ordered_disturbances
from ascento_train.curriculum import Curriculum
from ascento_train.physics import MujocoRolloutBackend, PhysicsBackend, sensor_layout
from ascento_train.tiles import TileGrid

# Critic terrain scan: 17 x 11 = 187 points on a 1.6 m x 1.0 m grid centred on the base,
# in the heading frame (paper: "sampled from a 1.6 x 1.0 m grid around the robot").
SCAN_X_M = np.linspace(-0.8, 0.8, 17)
SCAN_Y_M = np.linspace(-0.5, 0.5, 11)
_SX, _SY = np.meshgrid(SCAN_X_M, SCAN_Y_M, indexing="ij")
SCAN_POINTS = np.stack([_SX.ravel(), _SY.ravel()], axis=-1)  # (187, 2)
CONTACT_WINDOW_STEPS = 5
# Why an episode ended early, in the order the checks are reported (the first that holds);
# episodes["cause"] holds the index, -1 for a time-out. physics_reset: NaN or exploded state.
TERMINATION_CAUSES = ("base_contact", "thigh_contact", "tilt", "low_base", "off_tile",
                      "physics_reset")
PHYSICS_RESET_CAUSE = TERMINATION_CAUSES.index("physics_reset")
_OFF_TILE_CAUSE = TERMINATION_CAUSES.index("off_tile")

# Privileged terms (critic only): name, size, scale (paper's Table, "Privileged Information").
PRIVILEGED_TERMS = (
    ("linear_velocity_x", 1, 0.25),
    ("base_height", 1, 1.0),
    ("relative_goal_position", 3, 1.0),
    ("terrain_heights", len(SCAN_POINTS), 5.0),
    ("wheel_contact_forces", 6, 0.01),
    ("friction", 1, 1.0),
)
# Beyond the paper, appended after PRIVILEGED_TERMS when critic_inputs.time_left is on: time left
# in the episode in units of T (the normalizer starts it at the mean and variance of U(0, 1)).
TIME_LEFT_TERM = ("time_left", 1, 1.0)


def privileged_terms(config) -> tuple:
    """The privileged critic terms of ``config`` (name, size, scale), in input order; empty in
    the ablation 'no privileged info'."""
    if config.ablation.no_privileged:
        return ()
    return PRIVILEGED_TERMS + ((TIME_LEFT_TERM,) if config.critic_inputs.time_left else ())


@dataclass
class JointIndexing:
    """Where each actuator's joint sits in qpos/qvel (actuator order is the contract order)."""

    qpos: np.ndarray  # (6,)
    qvel: np.ndarray  # (6,)
    position_mask: np.ndarray  # (6,) bool: hips and knees

    @staticmethod
    def from_model(model: mujoco.MjModel, robot) -> "JointIndexing":
        joints = [model.joint(name).id for name in robot.joint_names]
        return JointIndexing(qpos=np.array([model.jnt_qposadr[j] for j in joints]),
                             qvel=np.array([model.jnt_dofadr[j] for j in joints]),
                             position_mask=robot.is_position_joint.copy())


THIGH_GEOMS = ("left_thigh", "right_thigh")


@dataclass(frozen=True)
class ThighGeometry:
    """The thigh capsules as the robot model file defines them, for their clearance above the
    terrain: each thigh body's place on the base, its hip axis, and points along the capsule's
    axis in the thigh's frame."""

    qpos_adr: np.ndarray  # (2,) the hips' qpos addresses
    body_pos: np.ndarray  # (2, 3) the thigh bodies' origins in the base frame, m
    joint_pos: np.ndarray  # (2, 3) the hip joints' anchors in the thigh frame, m
    joint_axis: np.ndarray  # (2, 3) unit hip axes in the thigh frame
    axis_points: np.ndarray  # (2, K, 3) along each capsule's axis, thigh frame, m
    radius_m: np.ndarray  # (2,)

    @staticmethod
    def from_model(model: mujoco.MjModel, points: int = 5) -> "ThighGeometry":
        base = model.body("base").id
        rows = []
        for name in THIGH_GEOMS:
            geom = model.geom(name)
            if int(geom.type[0]) != mujoco.mjtGeom.mjGEOM_CAPSULE:
                raise ValueError(f"thigh geom '{name}' is not a capsule in the robot model")
            body = int(geom.bodyid[0])
            if int(model.body_parentid[body]) != base or model.body_quat[body].tolist() != [1, 0, 0, 0]:
                raise ValueError(f"thigh geom '{name}': its body must hang from the base, unrotated")
            if model.body_jntnum[body] != 1:
                raise ValueError(f"thigh geom '{name}': its body must have one (hip) joint")
            joint = int(model.body_jntadr[body])
            radius, half = float(geom.size[0]), float(geom.size[1])
            along = np.linspace(-half, half, points)
            offsets = quat_rotate(np.broadcast_to(geom.quat, (points, 4)),
                                  np.stack([np.zeros(points), np.zeros(points), along], axis=1))
            rows.append((model.jnt_qposadr[joint], model.body_pos[body].copy(),
                         model.jnt_pos[joint].copy(), model.jnt_axis[joint].copy(),
                         geom.pos + offsets, radius))
        return ThighGeometry(*(np.array(column) for column in zip(*rows)))

    def clearance_m(self, qpos: np.ndarray, ground_height) -> np.ndarray:
        """(N, 2): the lowest point of each thigh capsule above the terrain under it, m.
        ``ground_height(x, y)`` takes (N, P) arrays of world coordinates."""
        n, k = len(qpos), self.axis_points.shape[1]
        angle = qpos[:, self.qpos_adr]  # (N, 2)
        # Rodrigues: each point about its hip axis (through the joint anchor) by the hip angle.
        v = np.broadcast_to(self.axis_points - self.joint_pos[:, None, :], (n, 2, k, 3))
        axis = np.broadcast_to(self.joint_axis[None, :, None, :], v.shape)
        cos, sin = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
        rotated = (v * cos + np.cross(axis, v) * sin
                   + axis * np.sum(axis * v, axis=-1, keepdims=True) * (1.0 - cos))
        in_base = self.body_pos[None, :, None, :] + self.joint_pos[None, :, None, :] + rotated
        quat = np.broadcast_to(qpos[:, None, None, 3:7], (n, 2, k, 4))
        world = qpos[:, None, None, :3] + quat_rotate(quat, in_base)
        ground = ground_height(world[..., 0].reshape(n, -1), world[..., 1].reshape(n, -1))
        above = world[..., 2] - ground.reshape(n, 2, k) - self.radius_m[None, :, None]
        return above.min(axis=-1)


def actor_inputs(gyro, quat_wxyz, base_xy, goal_xy, goal_yaw, height_command, stair_mode,
                 joint_positions, previous_joint_positions, last_action, control_period_s,
                 robot) -> ActorObservationInputs:
    """Physical inputs of the actor observation, batched; shared by training and
    ``observation_from_state`` so that both compute the same vector."""
    base_yaw = yaw_from_quat(quat_wxyz)
    position_mask = robot.is_position_joint
    return ActorObservationInputs(
        base_angular_velocity=gyro,
        base_quat_wxyz=quat_wxyz,
        goal_direction=goal_direction(goal_xy, base_xy, base_yaw),
        heading_error=heading_error(goal_yaw, base_yaw),
        height_command=height_command,
        stair_mode=stair_mode,
        joint_positions=(joint_positions[:, position_mask]
                         - robot.default_position_rad[position_mask]),
        joint_velocities=(joint_positions - previous_joint_positions) / control_period_s,
        last_action=last_action,
    )


def observation_from_state(model: mujoco.MjModel, data: mujoco.MjData, *, goal_xy, goal_yaw: float,
                           height_command_m: float, stair_mode: float, last_action,
                           previous_joint_positions, control_period_s: float = 0.02) -> np.ndarray:
    """Training's actor observation (27,) for one MjData, no noise: the reference the policy
    node's observation is checked against (joint velocity = position change over one period)."""
    robot = load_robot()
    idx = JointIndexing.from_model(model, robot)
    gyro = np.asarray(data.sensor("imu_gyro").data, dtype=np.float64)[None]
    quat = np.asarray(data.sensor("imu_quat").data, dtype=np.float64)[None]
    q = np.asarray(data.qpos[idx.qpos], dtype=np.float64)[None]
    inputs = actor_inputs(gyro, quat, np.asarray(data.qpos[:2])[None], np.asarray(goal_xy)[None],
                          np.array([goal_yaw]), np.array([height_command_m]), np.array([stair_mode]),
                          q, np.asarray(previous_joint_positions, dtype=np.float64)[None],
                          np.asarray(last_action, dtype=np.float64)[None], control_period_s, robot)
    return build_actor_observation(inputs)[0]


def actor_contract(config: TrainConfig):
    robot = load_robot()
    return contract_for_robot(robot, action_scale_position_rad=config.actions.leg_scale_rad,
                              action_scale_velocity_rad_s=config.actions.wheel_scale_rad_s,
                              action_clip=config.actions.clip,
                              control_period_s=config.sim.control_period_s)


class DelayRandomizer:
    """With probability p per env and step, the actor gets the previous step's observation."""

    def __init__(self, probability: float, rng: np.random.Generator):
        self.probability = float(probability)
        self.rng = rng
        self.previous: np.ndarray | None = None
        self.delayed_fraction = 0.0

    def apply(self, observation: np.ndarray, fresh: np.ndarray) -> np.ndarray:
        """``fresh`` (N,) bool marks envs just reset: they have no previous observation."""
        if self.previous is None or self.probability <= 0.0:
            out = observation
            self.delayed_fraction = 0.0
        else:
            delayed = (self.rng.random(len(observation)) < self.probability) & ~fresh
            out = np.where(delayed[:, None], self.previous, observation)
            self.delayed_fraction = float(delayed.mean())
        self.previous = observation.copy()
        return out


class AscentoStairEnv:
    """rsl_rl VecEnv of the position-based stair task (paper), ``num_envs`` robots."""

    def __init__(self, config: TrainConfig, num_envs: int | None = None, *, seed: int | None = None,
                 backend: PhysicsBackend | None = None, tiles: TileGrid | None = None,
                 training: bool = True, compute_critic: bool = True,
                 initial_levels: np.ndarray | None = None, disturbances=None):
        """``initial_levels``: each env's curriculum level from the start (an evaluation's spread
        over its tiles), set before the physics copies one model per env, so the first reset
        does not copy them all again. ``disturbances``: which of ``DISTURBANCES`` of
        ``config.randomization`` apply (the actor's observation noise, the one-step delay, the
        pushes); None = all of them when ``training``, none otherwise (an evaluation may ask
        for some, ``ascento eval --disturbed``)."""
        self.cfg = config
        self.robot = load_robot()
        self.num_envs = int(num_envs or config.ppo.num_envs)
        self.num_actions = self.robot.num_joints
        self.device = "cpu"
        self.training = training
        # Evaluation runs the actor only: the privileged critic terms (terrain scan) are skipped.
        self.compute_critic = compute_critic
        seed = config.run.seed if seed is None else seed
        self.rng = np.random.default_rng(seed)
        self.dt = config.sim.control_period_s
        self.decimation = config.sim.decimation
        self.max_episode_length = int(round(config.task.episode_length_s / self.dt))
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
        self.tiles = tiles or TileGrid(config.terrain.columns, config.terrain.num_levels,
                                       config.terrain.stairs_kinds, seed,
                                       config.terrain.height_grid_resolution_m,
                                       config.terrain.stairs_single_step_rows)
        self.curriculum = Curriculum(self.num_envs, self.tiles.num_columns, self.tiles.num_levels,
                                     config.terrain.start_level_max, config.task.success_radius_m,
                                     config.task.demote_radius_m, self.rng,
                                     config.terrain.column_env_weights or None,
                                     config.terrain.column_min_levels or None)
        if initial_levels is not None:
            levels = np.asarray(initial_levels, dtype=np.int64)
            if levels.shape != self.curriculum.levels.shape or \
                    not ((levels >= 0) & (levels < self.tiles.num_levels)).all():
                raise ValueError(f"initial_levels: {self.num_envs} levels in "
                                 f"[0, {self.tiles.num_levels - 1}] expected, got {levels!r}")
            self.curriculum.levels[:] = levels
        # The level each env's current episode plays: its curriculum level, or a lower one for a
        # replay episode (terrain.stairs_replay_fraction).
        self.episode_level = self.curriculum.levels.copy()
        tile_ids = self.tiles.index(self.curriculum.columns, self.episode_level)
        self.physics = backend or MujocoRolloutBackend(self.tiles.models, tile_ids,
                                                       config.sim.physics_threads)
        model0 = self.tiles.models[0]
        self.joints = JointIndexing.from_model(model0, self.robot)
        self.thighs = ThighGeometry.from_model(model0)
        self.sensors = sensor_layout(model0)
        self.contract = actor_contract(config)
        self.pos_mask = self.robot.is_position_joint
        self.action_scale = np.where(self.pos_mask, config.actions.leg_scale_rad,
                                     config.actions.wheel_scale_rad_s)
        self.action_offset = np.where(self.pos_mask, self.robot.default_position_rad, 0.0)
        self.ctrl_low = model0.actuator_ctrlrange[:, 0].copy()
        self.ctrl_high = model0.actuator_ctrlrange[:, 1].copy()
        if disturbances is None:
            disturbances = DISTURBANCES if training else ()
        self.disturbances = frozenset(ordered_disturbances(disturbances))
        self.delay = DelayRandomizer(
            config.randomization.delay_probability if "delay" in self.disturbances else 0.0,
            self.rng)
        self.noise_level = (config.randomization.observation_noise_level
                            if "noise" in self.disturbances else 0.0)
        best = R.position_best_episode_sum(config.rewards.position)
        if config.rewards.pos_bias_per_column:
            self.pos_bias_switch = R.ColumnPosBiasSwitch(
                self.tiles.num_columns, best, config.rewards.pos_bias_switch_fraction,
                config.rewards.pos_bias_running_mean_episodes)
        else:
            self.pos_bias_switch = R.PosBiasSwitch(best, config.rewards.pos_bias_switch_fraction,
                                                   config.rewards.pos_bias_running_mean_episodes)
        self.counters = {"physics_resets": 0, "clipped_actions": 0, "ctrl_outside_range": 0,
                         "falls": 0, "time_outs": 0, "off_tile": 0, "pushes": 0,
                         "stairs_replays": 0}
        self.termination_cause = np.full(self.num_envs, -1)
        # Contacts found on base, left thigh, right thigh during the last step, before any
        # reset that step did (sensor counts).
        self.last_body_contacts = np.zeros((self.num_envs, 3))
        # Evaluation forces the stair mode of a cell (bool on/off); None = the tile's own.
        self.stair_mode_override: float | None = None
        # Evaluation stops simulating envs whose trial is over (None = step all).
        self.active_envs: np.ndarray | None = None
        # Evaluation gives every trial a hold phase of this length (s) before its goal; None =
        # task.hold_then_go_fraction's episodes only (training).
        self.hold_first_s: float | None = None
        # Evaluation can keep the episode's stair mode through the hold (only the goal changes
        # at the go), to tell the goal jump's effect from the stair-mode switch's.
        self.hold_keeps_stair_mode = False
        self._alloc()
        self._reset_envs(np.arange(self.num_envs))
        self._obs = self._compute_observations(np.ones(self.num_envs, dtype=bool))

    # -- buffers -------------------------------------------------------------------------------
    def _alloc(self):
        n = self.num_envs
        self.goal_xy = np.zeros((n, 2))
        self.goal_z = np.zeros(n)
        self.goal_yaw = np.zeros(n)
        self.spawn_xy = np.zeros((n, 2))
        self.height_command = np.full(n, self.robot.default_base_height_m)
        self.stair_mode = np.zeros(n)
        self.last_action = np.zeros((n, 6))
        self.prev_joint_pos = np.zeros((n, 6))
        self.prev_joint_vel = np.zeros((n, 6))
        self.step_count = np.zeros(n, dtype=np.int64)
        self.push_timer_s = np.zeros(n)
        # randomization.undisturbed_episode_fraction: this episode runs without noise, delay
        # and pushes.
        self.undisturbed = np.zeros(n, dtype=bool)
        self.replay_episode = np.zeros(n, dtype=bool)
        self.wheel_force_history = np.zeros((n, CONTACT_WINDOW_STEPS, 6))
        # thigh_clearance_potential's shortfall on the previous step (NaN: the episode's first).
        self.thigh_shortfall_before = np.full(n, np.nan)
        self.wheel_air_time_s = np.zeros((n, 2))
        self.friction = np.ones(n)
        self.full_episode = np.ones(n, dtype=bool)
        self.episode_sums: dict[str, np.ndarray] = {}
        # Diagnostic, not a reward: sum of |base yaw rate| (rad/s) over the episode's steps.
        self.episode_yaw_rate_abs_sum = np.zeros(n)
        self.hold_position = np.zeros(n, dtype=bool)
        # Hold-then-go episodes: the step count at which the pending goal and stair mode take
        # over (0 = none), and each episode's length in steps (T after the go).
        self.go_step = np.zeros(n, dtype=np.int64)
        self.episode_steps = np.full(n, self.max_episode_length, dtype=np.int64)
        self.pending_goal_xy = np.zeros((n, 2))
        self.pending_goal_yaw = np.zeros(n)
        self.pending_goal_z = np.zeros(n)
        self.pending_stair_mode = np.zeros(n)

    @property
    def tile_ids(self) -> np.ndarray:
        return self.tiles.index(self.curriculum.columns, self.episode_level)

    # -- resets --------------------------------------------------------------------------------
    def _reset_envs(self, env_ids: np.ndarray):
        if env_ids.size == 0:
            return
        cfg, rng, k = self.cfg, self.rng, env_ids.size
        replay_fraction = cfg.terrain.stairs_replay_fraction if self.training else 0.0
        own_tiles = self.tiles.index(self.curriculum.columns[env_ids],
                                     self.curriculum.levels[env_ids])
        levels, replay = self.curriculum.episode_levels(env_ids, self.tiles.stairs[own_tiles],
                                                        replay_fraction)
        self.episode_level[env_ids] = levels
        self.replay_episode[env_ids] = replay
        self.counters["stairs_replays"] += int(replay.sum())
        tile_ids = self.tile_ids[env_ids]
        for tile in np.unique(tile_ids):
            self.physics.set_env_model(env_ids[tile_ids == tile], int(tile))
        rz = cfg.randomization
        friction = rng.uniform(*rz.friction_range, size=k)
        self.friction[env_ids] = friction
        self.physics.randomize(env_ids, friction, rng.uniform(*rz.added_base_mass_kg, size=k),
                               rng.uniform(*rz.motor_strength_range, size=k),
                               rng.uniform(*rz.pd_gain_range, size=k))
        spawn_xy, spawn_yaw, goal_xy, goal_yaw = self._sample_spawn_and_goal(tile_ids)
        # Drawn only when asked for, so that the random stream (and every recorded
        # evaluation) of a config without it stays as it was.
        if self.training and rz.undisturbed_episode_fraction > 0.0:
            self.undisturbed[env_ids] = rng.random(k) < rz.undisturbed_episode_fraction
        hold = rng.random(k) < cfg.task.hold_position_fraction
        goal_xy[hold] = spawn_xy[hold]
        goal_yaw[hold] = wrap_angle(spawn_yaw[hold] + self._hold_heading_offsets(int(hold.sum())))
        self.hold_position[env_ids] = hold
        self.spawn_xy[env_ids] = spawn_xy
        self.goal_xy[env_ids] = goal_xy
        self.goal_yaw[env_ids] = goal_yaw
        self.goal_z[env_ids] = self.tiles.heights.lookup(tile_ids, goal_xy[:, 0], goal_xy[:, 1])
        self.height_command[env_ids] = rng.uniform(*self.robot.height_command_range_m, size=k)
        stairs = self.tiles.stairs[tile_ids].astype(np.float64)
        fraction = cfg.task.stair_mode_on_other_terrains_fraction if self.training else 0.0
        if fraction > 0.0:
            stairs = np.where(rng.random(k) < fraction, 1.0, stairs)
        self.stair_mode[env_ids] = 0.0 if cfg.ablation.no_bool else stairs
        if self.stair_mode_override is not None:
            self.stair_mode[env_ids] = self.stair_mode_override

        ground = self.tiles.heights.lookup(tile_ids, spawn_xy[:, 0], spawn_xy[:, 1])
        self._draw_hold_then_go(env_ids, hold, spawn_xy, spawn_yaw, ground)
        qpos = np.zeros((k, self.physics.nq))
        qpos[:, :2] = spawn_xy
        qpos[:, 2] = ground + self.robot.default_base_height_m + 0.01
        qpos[:, 3:7] = quat_from_yaw(spawn_yaw)
        joint_q = np.tile(self.robot.default_position_rad, (k, 1))
        joint_q[:, self.pos_mask] += rng.uniform(-0.05, 0.05, size=(k, int(self.pos_mask.sum())))
        qpos[:, self.joints.qpos] = joint_q
        qvel = np.zeros((k, self.physics.nv))
        self.physics.set_state(env_ids, qpos, qvel)

        self.last_action[env_ids] = 0.0
        self.prev_joint_pos[env_ids] = joint_q
        self.prev_joint_vel[env_ids] = 0.0
        self.step_count[env_ids] = 0
        self.episode_yaw_rate_abs_sum[env_ids] = 0.0
        self.full_episode[env_ids] = True
        self.push_timer_s[env_ids] = rng.uniform(0.5, 1.0, size=k) * rz.push_interval_s
        self.wheel_force_history[env_ids] = 0.0
        self.wheel_air_time_s[env_ids] = 0.0
        self.thigh_shortfall_before[env_ids] = np.nan
        for sums in self.episode_sums.values():
            sums[env_ids] = 0.0

    def holding(self) -> np.ndarray:
        """Which envs are told to hold position now: a hold-position episode, or a hold-then-go
        episode before its go (the go is applied at the end of step ``go_step``)."""
        return self.hold_position | ((self.go_step > 0) & (self.step_count <= self.go_step))

    def _hold_heading_offsets(self, count: int) -> np.ndarray:
        """Goal heading - spawn heading of ``count`` hold-position episodes: a magnitude from
        task.hold_heading_error_rad with a random sign (all zero for the default [0, 0], and
        then no draw, so that the rng stream of earlier runs is unchanged)."""
        lo, hi = self.cfg.task.hold_heading_error_rad
        if hi == 0.0 or count == 0:
            return np.zeros(count)
        magnitude = self.rng.uniform(lo, hi, size=count)
        return np.where(self.rng.random(count) < 0.5, -magnitude, magnitude)

    def _draw_hold_then_go(self, env_ids, hold_position, spawn_xy, spawn_yaw, ground):
        """Move the drawn goal and stair mode of hold-then-go episodes to the pending buffers and
        hold at the spawn with stair mode off until ``go_step``."""
        task, k = self.cfg.task, env_ids.size
        go_steps = np.zeros(k, dtype=np.int64)
        if self.hold_first_s is not None:
            go_steps[:] = int(round(self.hold_first_s / self.dt))
        elif self.training and task.hold_then_go_fraction > 0.0:
            chosen = (self.rng.random(k) < task.hold_then_go_fraction) & ~hold_position
            hold_s = self.rng.uniform(*task.hold_then_go_s, size=k)
            go_steps = np.where(chosen, np.maximum(1, np.round(hold_s / self.dt)), 0).astype(np.int64)
        self.go_step[env_ids] = go_steps
        self.episode_steps[env_ids] = self.max_episode_length + go_steps
        holding = go_steps > 0
        ids = env_ids[holding]
        if ids.size == 0:
            return
        self.pending_goal_xy[ids] = self.goal_xy[ids]
        self.pending_goal_yaw[ids] = self.goal_yaw[ids]
        self.pending_goal_z[ids] = self.goal_z[ids]
        self.pending_stair_mode[ids] = self.stair_mode[ids]
        self.goal_xy[ids] = spawn_xy[holding]
        self.goal_yaw[ids] = spawn_yaw[holding]
        self.goal_z[ids] = ground[holding]
        if not self.hold_keeps_stair_mode:
            self.stair_mode[ids] = 0.0

    def _apply_go(self, ids: np.ndarray):
        self.goal_xy[ids] = self.pending_goal_xy[ids]
        self.goal_yaw[ids] = self.pending_goal_yaw[ids]
        self.goal_z[ids] = self.pending_goal_z[ids]
        self.stair_mode[ids] = self.pending_stair_mode[ids]

    def _sample_spawn_and_goal(self, tile_ids):
        """Paper: on steps/stairs spawn 0.3-1.0 m before the first riser facing it (+-0.1 rad),
        goal on top with a heading in the same range; elsewhere spawn in the middle, goal within
        a 1 m radius with a random heading."""
        task, rng, k = self.cfg.task, self.rng, len(tile_ids)
        spawn_xy = np.zeros((k, 2))
        goal_xy = np.zeros((k, 2))
        spawn_yaw = rng.uniform(-np.pi, np.pi, size=k)
        goal_yaw = rng.uniform(-np.pi, np.pi, size=k)
        on_step_tile = np.zeros(k, dtype=bool)
        for j, tile_id in enumerate(tile_ids):
            info = self.tiles.tiles[tile_id].terrain.info
            if "step_x_m" in info:
                lo, hi = task.spawn_distance_to_step_m
                spawn_xy[j] = (info["step_x_m"] - rng.uniform(lo, hi), rng.uniform(-1.0, 1.0))
                top = info.get("platform_start_x_m", info["step_x_m"])
                g_lo, g_hi = task.goal_beyond_top_edge_m
                g_hi = min(g_hi, info.get("platform_length_m", g_hi + 1.0) - 0.3)
                goal_xy[j] = (top + rng.uniform(g_lo, max(g_lo, g_hi)),
                              spawn_xy[j, 1] + rng.uniform(-0.2, 0.2))
                spawn_yaw[j] = rng.uniform(-task.spawn_yaw_noise_rad, task.spawn_yaw_noise_rad)
                goal_yaw[j] = rng.uniform(-task.spawn_yaw_noise_rad, task.spawn_yaw_noise_rad)
                on_step_tile[j] = True
            else:
                centre = np.asarray(info.get("spawn_xy_m", (0.0, 0.0)), dtype=np.float64)
                radius = float(info.get("goal_radius_m", task.goal_radius_m))
                spawn_xy[j] = centre
                r = radius * np.sqrt(rng.random())
                a = rng.uniform(-np.pi, np.pi)
                goal_xy[j] = centre + r * np.array([np.cos(a), np.sin(a)])
        if task.stairs_spawn_yaw_wide_fraction > 0.0 and on_step_tile.any():
            # Drawn only when asked for, so that the rng stream of earlier runs is unchanged.
            wide = on_step_tile & (rng.random(k) < task.stairs_spawn_yaw_wide_fraction)
            lo, hi = task.stairs_spawn_yaw_wide_rad
            magnitude = rng.uniform(lo, hi, size=int(wide.sum()))
            spawn_yaw[wide] = np.where(rng.random(magnitude.size) < 0.5, -magnitude, magnitude)
        return spawn_xy, spawn_yaw, goal_xy, goal_yaw

    # -- rsl_rl VecEnv -------------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        return self._obs

    def reset(self):
        self._reset_envs(np.arange(self.num_envs))
        self._obs = self._compute_observations(np.ones(self.num_envs, dtype=bool))
        return self._obs

    def randomize_episode_progress(self):
        """Spread the first episodes over the horizon so that resets do not come in lockstep;
        these truncated first episodes do not move the curriculum."""
        self.step_count[:] = self.rng.integers(0, self.max_episode_length, size=self.num_envs)
        self.full_episode[:] = False
        self._apply_go(np.flatnonzero((self.go_step > 0) & (self.step_count >= self.go_step)))
        self.episode_length_buf[:] = torch.from_numpy(self.step_count)

    def decode_actions(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        clip = self.cfg.actions.clip
        clipped = np.clip(actions, -clip, clip)
        self.counters["clipped_actions"] += int(np.count_nonzero(clipped != actions))
        ctrl = self.action_offset + self.action_scale * clipped
        outside = (ctrl < self.ctrl_low) | (ctrl > self.ctrl_high)
        self.counters["ctrl_outside_range"] += int(np.count_nonzero(outside))
        return clipped, ctrl

    def step(self, actions: torch.Tensor):
        a = actions.detach().cpu().numpy().astype(np.float64)
        a = np.where(np.isfinite(a), a, 0.0)
        clipped, ctrl = self.decode_actions(a)
        # Joint positions of the previous control step: the observation's joint velocities are
        # the position change over this period (as on the robot), so keep them past the update
        # of prev_joint_pos below (which already holds this step's positions for the next one).
        observation_previous_joint_pos = self.prev_joint_pos.copy()
        self.physics.step(ctrl, self.decimation, self.active_envs)
        self.step_count += 1
        state = self._read_state()
        # Kept past the resets below, which overwrite the physics' contact readings of the
        # envs they restart (the contact that ended an episode would read as none).
        self.last_body_contacts = state["body_contacts"].copy()
        bad = state["bad"]
        rew, terms = self._rewards(state, clipped)
        self.episode_yaw_rate_abs_sum += np.abs(state["gyro"][:, 2])
        self.last_action = clipped
        self.prev_joint_pos = state["joint_pos"]
        self.prev_joint_vel = state["joint_vel"]

        terminated = self._terminations(state)
        time_out = self.step_count >= self.episode_steps
        done = terminated | time_out | bad
        rew = np.where(terminated & ~time_out, rew + self.cfg.rewards.termination, rew)
        rew = np.where(bad, 0.0, rew)
        if bad.any():
            self.counters["physics_resets"] += int(bad.sum())
        extras = self._finish_episodes(done, time_out & ~terminated & ~bad, state, terms)
        fresh = np.zeros(self.num_envs, dtype=bool)
        done_ids = np.flatnonzero(done)
        if done_ids.size:
            self._reset_envs(done_ids)
            fresh[done_ids] = True
            # a fresh episode starts at rest: its previous positions are its reset positions
            observation_previous_joint_pos[done_ids] = self.prev_joint_pos[done_ids]
        go = (self.go_step > 0) & (self.step_count == self.go_step)
        if go.any():
            self._apply_go(np.flatnonzero(go))
        self._apply_pushes()
        self._obs = self._compute_observations(fresh, observation_previous_joint_pos)
        self.episode_length_buf[:] = torch.from_numpy(self.step_count)
        return (self._obs, torch.from_numpy(rew.astype(np.float32)),
                torch.from_numpy(done.astype(np.int64)), extras)

    # -- state, rewards, terminations ----------------------------------------------------------
    def _read_state(self) -> dict:
        qpos, qvel, sd = self.physics.qpos, self.physics.qvel, self.physics.sensordata
        bad = ~(np.isfinite(qpos).all(1) & np.isfinite(qvel).all(1) & np.isfinite(sd).all(1))
        bad |= np.abs(qvel).max(1) > 1e3
        bad |= self.physics.diverged
        qpos = np.where(bad[:, None], 0.0, qpos)
        qvel = np.where(bad[:, None], 0.0, qvel)
        sd = np.where(bad[:, None], 0.0, sd)
        # Orientation and angular velocity from the state itself (= the IMU sensors after a
        # forward pass; rollout's sensordata lags the final substep's integration by 2 ms).
        quat = qpos[:, 3:7].copy()
        quat[bad] = (1.0, 0.0, 0.0, 0.0)
        base_xy = qpos[:, :2]
        ground = self.tiles.heights.lookup(self.tile_ids, base_xy[:, 0], base_xy[:, 1])
        yaw = yaw_from_quat(quat)
        tile_ids = self.tile_ids
        support = support_height_m(
            lambda x, y: self.tiles.heights.lookup(tile_ids, x, y), base_xy[:, 0], base_xy[:, 1],
            yaw, self.cfg.task.low_base_support_reach_m)
        joint_pos = qpos[:, self.joints.qpos]
        joint_vel = (joint_pos - self.prev_joint_pos) / self.dt
        force = sd[:, self.sensors.wheel_force]
        self.wheel_force_history = np.roll(self.wheel_force_history, 1, axis=1)
        self.wheel_force_history[:, 0] = force
        return {"bad": bad, "qpos": qpos, "qvel": qvel, "quat": quat, "base_xy": base_xy,
                "wheel_force": force,
                "base_z": qpos[:, 2], "ground": ground, "height": qpos[:, 2] - ground,
                "height_above_support": qpos[:, 2] - support,
                "lin_vel_world": qvel[:, :3], "gyro": qvel[:, 3:6],
                "joint_pos": joint_pos, "joint_vel": joint_vel,
                "torque": sd[:, self.sensors.actuator_force],
                "body_contacts": self.physics.sensordata_max[:, self.sensors.body_contacts],
                "yaw": yaw}

    def _rewards(self, s: dict, action: np.ndarray):
        rc, task, dt = self.cfg.rewards, self.cfg.task, self.dt
        to_goal = self.goal_xy - s["base_xy"]
        distance = np.linalg.norm(to_goal, axis=1)
        v_xy = s["lin_vel_world"][:, :2]
        speed = np.linalg.norm(v_xy, axis=1)
        # Reward #1's window is the last T_r of the T after the go (hold-then-go episodes).
        time_s = (self.step_count - self.go_step) * dt
        # Direction to the goal in the heading frame (0 = facing it): #4's input, and kept in
        # the state for the episode's final_bearing_error_rad.
        s["bearing_error"] = wrap_angle(np.arctan2(to_goal[:, 1], to_goal[:, 0]) - s["yaw"])
        terms = {
            "position": R.position(distance, time_s, task.episode_length_s, task.reward_window_s,
                                   rc.position, dt),
            "pos_bias": (np.where(self.pos_bias_switch.active_envs(self.curriculum.columns),
                                  R.pos_bias(v_xy, to_goal, rc.pos_bias, dt), 0.0)
                         if self.pos_bias_switch.active else np.zeros(self.num_envs)),
            "stall": R.stall(self._stall_speed(speed, v_xy, to_goal, distance), distance,
                             rc.stall_speed_m_s, rc.near_goal_m, rc.stall, dt),
            "face_goal": R.face_goal(s["bearing_error"], distance, rc.near_goal_m, rc.face_goal,
                                     dt),
            "upright": R.squared_norm(projected_gravity(s["quat"])[:, :2], rc.upright, dt),
            "base_height": R.base_height(s["height"], self.height_command, rc.base_height, dt),
            "action_rate": R.squared_norm(action - self.last_action, rc.action_rate, dt),
            "joint_acceleration": R.squared_norm((s["joint_vel"] - self.prev_joint_vel) / dt,
                                                 rc.joint_acceleration, dt),
            "joint_velocity": R.squared_norm(s["joint_vel"][:, self.pos_mask], rc.joint_velocity, dt),
            "torque": R.squared_norm(s["torque"], rc.torque, dt),
            "wheel_speed": R.squared_norm(s["joint_vel"][:, ~self.pos_mask], rc.wheel_speed, dt),
        }
        if rc.yaw_rate != 0.0:
            terms["yaw_rate"] = R.yaw_rate_beyond(s["gyro"][:, 2], rc.yaw_rate_free_rad_s,
                                                  rc.yaw_rate, dt)
        heading_error = wrap_angle(self.goal_yaw - s["yaw"])
        if rc.heading_near_goal > 0.0:
            terms["heading_near_goal"] = R.heading_near_goal(
                heading_error, distance, rc.near_goal_m, rc.heading_near_goal, dt)
        if rc.hold_heading > 0.0:
            terms["hold_heading"] = R.hold_heading(heading_error, self.holding(),
                                                   rc.hold_heading, dt)
        if rc.beside_goal > 0.0:
            terms["beside_goal"] = R.beside_goal(s["bearing_error"], distance,
                                                 rc.beside_goal_inner_m, rc.near_goal_m,
                                                 rc.beside_goal, dt)
        if rc.approach_speed != 0.0:
            terms["approach_speed"] = R.approach_speed(speed, distance, rc.approach_speed_per_s,
                                                       rc.approach_speed, dt)
        if rc.retreat != 0.0:
            active = self._paid_tiles(rc.retreat_stairs_only)
            terms["retreat"] = R.retreat(v_xy, to_goal, distance, rc.near_goal_m, active,
                                         rc.retreat, dt)
        if rc.position_precise > 0.0:
            terms["position_precise"] = R.position_precise(
                distance, time_s, task.episode_length_s, task.reward_window_s,
                rc.position_precise_sigma_m, rc.position_precise, dt)
        if rc.wheel_air_time > 0.0:
            force = s["wheel_force"].reshape(-1, 2, 3)
            in_contact = np.linalg.norm(force, axis=2) > rc.wheel_contact_force_n
            touchdown, landed_after_s, self.wheel_air_time_s = R.update_air_time(
                self.wheel_air_time_s, in_contact, dt)
            # Not right after a reset: the spawn drops the robot from 1 cm, a landing of its own.
            active = (distance > rc.near_goal_m) & (self.step_count > 5)
            if rc.wheel_air_time_stairs_only:
                active &= self.tiles.stairs[self.tile_ids]
            terms["wheel_air_time"] = R.wheel_air_time(landed_after_s, touchdown,
                                                       rc.wheel_air_time_threshold_s, active,
                                                       rc.wheel_air_time, dt)
        if rc.thigh_clearance != 0.0:
            tile_ids = self.tile_ids
            clearance = self.thighs.clearance_m(
                s["qpos"], lambda x, y: self.tiles.heights.lookup(tile_ids, x, y))
            active = self._paid_tiles(rc.thigh_clearance_stairs_only)
            if rc.thigh_clearance_potential:
                shortfall = R.thigh_shortfall(clearance, rc.thigh_clearance_margin_m, active)
                terms["thigh_clearance"] = rc.thigh_clearance * R.potential_change(
                    shortfall, self.thigh_shortfall_before)
                self.thigh_shortfall_before = shortfall
            else:
                terms["thigh_clearance"] = R.thigh_clearance(
                    clearance, rc.thigh_clearance_margin_m, active, rc.thigh_clearance, dt)
        if rc.thigh_contact != 0.0:
            terms["thigh_contact"] = R.contact_count(s["body_contacts"][:, 1:3] > 0,
                                                     rc.thigh_contact, dt)
        # The first step after a reset has no valid previous joint velocity: no acceleration term.
        terms["joint_acceleration"] = np.where(self.step_count <= 1, 0.0, terms["joint_acceleration"])
        if not self.episode_sums:
            self.episode_sums = {k: np.zeros(self.num_envs) for k in terms}
        for name, value in terms.items():
            self.episode_sums[name] += value
        s["distance"] = distance
        return sum(terms.values()), terms

    def _paid_tiles(self, stairs_only: bool) -> np.ndarray:
        """(N,) bool: the envs a term with a ``*_stairs_only`` switch pays on."""
        return (self.tiles.stairs[self.tile_ids] if stairs_only
                else np.ones(self.num_envs, dtype=bool))

    def _stall_speed(self, speed, v_xy, to_goal, distance) -> np.ndarray:
        """The speed #3 compares with its threshold: |v|, or on stairs tiles with
        ``rewards.stall_on_progress`` the speed toward the goal. Why: the dips of a fine-tune's
        step reads are trials that reach the riser and drive to and fro before it at ~0.2 m/s
        until the 6 s run out (docs/training.md, runs/a60), fast enough by |v| never to pay #3."""
        if not self.cfg.rewards.stall_on_progress:
            return speed
        toward = R.speed_toward_goal(v_xy, to_goal, distance)
        return np.where(self.tiles.stairs[self.tile_ids], toward, speed)

    def _terminations(self, s: dict) -> np.ndarray:
        """Which envs fell; ``self.termination_cause`` gets each one's cause (TERMINATION_CAUSES
        index, the first that holds in that order; -1 = none)."""
        task = self.cfg.task
        gravity_z = projected_gravity(s["quat"])[:, 2]
        contacts = s["body_contacts"] > 0  # base, left thigh, right thigh
        limit = self.tiles.half_extent_m - 0.3
        thigh = (contacts[:, 1] | contacts[:, 2]) if task.terminate_on_thigh_contact \
            else np.zeros(len(contacts), dtype=bool)
        conditions = np.stack([
            contacts[:, 0], thigh,
            gravity_z > -np.cos(task.max_tilt_rad),
            s["height_above_support"] < task.min_base_height_m,
            (np.abs(s["base_xy"]) > limit).any(axis=1)])
        fell = conditions.any(axis=0)
        self.termination_cause = np.where(fell, conditions.argmax(axis=0), -1)
        self.counters["off_tile"] += int(conditions[_OFF_TILE_CAUSE].sum())
        return fell

    def _finish_episodes(self, done, time_out, s, terms) -> dict:
        ids = np.flatnonzero(done)
        extras = {"log": {}}
        if ids.size == 0:
            return extras
        distance = s["distance"][ids]
        # Full-length episodes at the env's own level: only these move the curriculum and the
        # reward #2 switch, and only these count in the training log's success rates.
        full = self.full_episode[ids] & self.training & ~self.replay_episode[ids]
        fell = ~time_out[ids]
        self.counters["falls"] += int(fell.sum())
        self.counters["time_outs"] += int((~fell).sum())
        # Success: within the radius at the end of a full-length episode; a fall fails.
        final = np.where(fell, np.inf, distance)
        if self.training:
            self.curriculum.update(ids[full], final[full])
        if self.training:
            self.pos_bias_switch.update(self.episode_sums["position"][ids][full],
                                        self.curriculum.columns[ids][full])
        extras["episodes"] = {
            "env_ids": ids, "final_distance": final, "success": final < self.cfg.task.success_radius_m,
            "column": self.curriculum.columns[ids], "fell": fell, "full": full,
            "replay": self.replay_episode[ids].copy(),
            "cause": np.where(fell, np.where(s["bad"][ids], PHYSICS_RESET_CAUSE,
                                             self.termination_cause[ids]), -1),
            "length_s": self.step_count[ids] * self.dt,
            # Diagnostic: direction to the goal in the heading frame at the end, rad (0 = facing
            # it); a robot beside its goal that never turned ends near +-pi/2.
            "final_bearing_error_rad": s["bearing_error"][ids],
            "yaw_rate_abs_mean_rad_s": (self.episode_yaw_rate_abs_sum[ids]
                                        / np.maximum(self.step_count[ids], 1)),
            "sums": {k: v[ids].copy() for k, v in self.episode_sums.items()},
        }
        return extras

    def _apply_pushes(self):
        rz = self.cfg.randomization
        if "pushes" not in self.disturbances or rz.push_max_speed_m_s <= 0.0:
            return
        self.push_timer_s -= self.dt
        ids = np.flatnonzero(self.push_timer_s <= 0.0)
        if ids.size == 0:
            return
        self.push_timer_s[ids] = rz.push_interval_s
        ids = ids[~self.undisturbed[ids]]
        if ids.size == 0:
            return
        magnitude = self.rng.uniform(0.0, rz.push_max_speed_m_s, size=ids.size)
        angle = self.rng.uniform(-np.pi, np.pi, size=ids.size)
        qvel = self.physics.qvel[ids].copy()
        qvel[:, 0] += magnitude * np.cos(angle)
        qvel[:, 1] += magnitude * np.sin(angle)
        self.physics.set_state(ids, self.physics.qpos[ids].copy(), qvel)
        self.counters["pushes"] += int(ids.size)

    # -- observations --------------------------------------------------------------------------
    def _compute_observations(self, fresh: np.ndarray,
                              previous_joint_pos: np.ndarray | None = None) -> TensorDict:
        qpos, qvel = self.physics.qpos, self.physics.qvel
        # The imu site sits in the base frame without rotation: its gyro is the free joint's
        # body-frame angular velocity and its framequat the base quaternion.
        quat = qpos[:, 3:7]
        gyro = qvel[:, 3:6]
        base_xy = qpos[:, :2]
        joint_pos = qpos[:, self.joints.qpos]
        inputs = actor_inputs(gyro, quat, base_xy, self.goal_xy, self.goal_yaw, self.height_command,
                              self.stair_mode, joint_pos,
                              self.prev_joint_pos if previous_joint_pos is None else previous_joint_pos,
                              self.last_action, self.dt, self.robot)
        clean = build_actor_observation(inputs)
        if self.noise_level > 0.0:
            noisy = build_actor_observation(inputs, rng=self.rng, noise_level=self.noise_level)
            if self.undisturbed.any():
                noisy = np.where(self.undisturbed[:, None], clean, noisy)
        else:
            noisy = clean
        # An undisturbed episode's observation is never delayed: treated as fresh.
        actor = self.delay.apply(noisy, fresh | self.undisturbed)
        if self.cfg.ablation.no_privileged or not self.compute_critic:
            critic = clean
        else:
            critic = np.concatenate([clean, self._privileged(qpos, quat, base_xy)], axis=1)
        return TensorDict({"policy": torch.from_numpy(actor),
                           "critic": torch.from_numpy(critic.astype(np.float32))},
                          batch_size=[self.num_envs])

    def _privileged(self, qpos, quat, base_xy) -> np.ndarray:
        tile_ids = self.tile_ids
        yaw = yaw_from_quat(quat)
        heading = quat_from_yaw(yaw)
        lin_vel_base = quat_rotate_inverse(quat, self.physics.qvel[:, :3])
        ground = self.tiles.heights.lookup(tile_ids, base_xy[:, 0], base_xy[:, 1])
        rel_goal = np.stack([self.goal_xy[:, 0] - base_xy[:, 0], self.goal_xy[:, 1] - base_xy[:, 1],
                             self.goal_z - ground], axis=1)
        rel_goal_heading = quat_rotate_inverse(heading, rel_goal)
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        px = base_xy[:, :1] + c * SCAN_POINTS[:, 0] - s * SCAN_POINTS[:, 1]
        py = base_xy[:, 1:] + s * SCAN_POINTS[:, 0] + c * SCAN_POINTS[:, 1]
        scan = np.clip(self.tiles.heights.lookup(tile_ids, px, py) - ground[:, None], -1.0, 1.0)
        forces = self.wheel_force_history.mean(axis=1)
        parts = [lin_vel_base[:, :1], (qpos[:, 2] - ground)[:, None], rel_goal_heading, scan,
                 forces, self.friction[:, None]]
        if self.cfg.critic_inputs.time_left:
            parts.append(((self.episode_steps - self.step_count) / self.max_episode_length)[:, None])
        terms = privileged_terms(self.cfg)
        assert len(parts) == len(terms)
        return np.concatenate([p * scale for p, (_, _, scale) in zip(parts, terms)], axis=1)

    @property
    def critic_size(self) -> int:
        return observation_size(ACTOR_TERMS) + sum(t[1] for t in privileged_terms(self.cfg))
