"""The simulated robot: MuJoCo twin, motor emulation, IMU, pushes (MuJoCo, no rclpy).

Motors are the MJCF's own position/velocity actuators, so the gains come from the model that
training uses too. A :class:`~ascento_core.joint_command.JointCommand` becomes the actuators'
affine law ``force = gain*ctrl + bias_q*q + bias_qd*qd`` (``ascento_core.joint_command.motor_law``),
written into the actuator parameters; MuJoCo clamps to ``forcerange`` (the torque limit). The
actuators' ``ctrlrange`` is lifted: with feed-forward terms in ctrl it is no longer a joint angle,
and targets are already clamped (and counted) by ``parse_joint_command``.

Time is an integer count of physics steps, so stamps are exact and a run is deterministic in its
seed. A control period is a whole number of sensor periods, a sensor period a whole number of
physics steps.
"""
from __future__ import annotations

import collections
import json
from dataclasses import dataclass

import mujoco
import numpy as np

from ascento_core.config import ConfigError
from ascento_core.joint_command import (
    CommandCounters,
    CommandRejected,
    CommandWatchdog,
    JointCommand,
    MotorLaw,
    motor_law,
    parse_joint_command,
)
from ascento_core.math3d import quat_from_axis_angle, quat_from_yaw, quat_multiply, quat_rotate_inverse
from ascento_core.robot import RobotSpec, load_robot
from ascento_core.terrain import Terrain, TerrainError, make_terrain
from ascento_core.twin import build_twin_spec
from ascento_sim_bridge.config import SimConfig

WHEEL_GEOMS = ("left_wheel", "right_wheel")


@dataclass
class SensorSample:
    """What the robot's own sensors report at ``stamp_ns`` (sim time)."""

    stamp_ns: int
    orientation_wxyz: np.ndarray  # world -> imu
    angular_velocity_rad_s: np.ndarray  # imu frame
    linear_acceleration_m_s2: np.ndarray  # specific force, imu frame
    joint_position_rad: np.ndarray  # joint order; wheels unwrapped
    joint_velocity_rad_s: np.ndarray
    joint_effort_nm: np.ndarray  # applied actuator torque (after the torque limit)
    period_start: bool  # first sample of a control period (the one a command answers)


@dataclass
class GroundTruth:
    stamp_ns: int
    position_m: np.ndarray  # base origin, world
    orientation_wxyz: np.ndarray  # world -> base
    linear_velocity_m_s: np.ndarray  # base frame
    angular_velocity_rad_s: np.ndarray  # base frame
    wheel_contact_force_n: np.ndarray  # (6,): left xyz, right xyz, world frame, on the wheels


def _whole(ratio: float, key: str, what: str) -> int:
    count = int(round(ratio))
    if count < 1 or abs(ratio - count) > 1e-6:
        raise ConfigError(f"{key}: {what} must be a whole number >= 1, got {ratio:.6g}")
    return count


class SimRobot:
    """One simulated robot on one terrain; steps a control period at a time."""

    def __init__(self, config: SimConfig, robot: RobotSpec | None = None):
        self.config = config
        self.robot = robot or load_robot()
        try:
            self.terrain: Terrain = make_terrain(config.terrain.kind, config.seed,
                                                 **config.terrain.params)
        except TerrainError as error:
            raise ConfigError(f"terrain: {error}") from None
        dt = self.robot.physics_timestep_s
        self.physics_dt_ns = int(round(dt * 1e9))
        self.steps_per_sample = _whole(1.0 / (config.sensor_rate_hz * dt), "sensor_rate_hz",
                                       f"sensor period / physics step ({dt} s)")
        self.samples_per_period = _whole(config.sensor_rate_hz / config.control_rate_hz,
                                         "control_rate_hz", "sensor rate / control rate")
        self.samples_per_ground_truth = _whole(config.sensor_rate_hz / config.ground_truth_rate_hz,
                                               "ground_truth_rate_hz",
                                               "sensor rate / ground truth rate")
        self.latency_steps = int(round(config.actuator_latency_s / dt))
        if abs(self.latency_steps * dt - config.actuator_latency_s) > 1e-9:
            raise ConfigError(f"actuator_latency_s: must be a whole number of physics steps "
                              f"({dt} s), got {config.actuator_latency_s}")
        self.spawn_position_m, self.spawn_orientation_wxyz = self._spawn_pose()
        self.model = self._build_model()
        self.data = mujoco.MjData(self.model)
        self._index_model()

        seeds = np.random.SeedSequence(config.seed).spawn(2)
        self._noise_rng = np.random.default_rng(seeds[0])
        self._push_rng = np.random.default_rng(seeds[1])
        self.counters = CommandCounters()
        self.watchdog = CommandWatchdog(config.command_timeout_s, self.counters)
        self._law: MotorLaw | None = None  # the law of the watchdog's active command
        self.step_count = 0  # never reset: sim time stays monotonic across episodes
        self.episode = 0
        self.episode_start_step = 0
        self.pushes = 0
        self.overspeed_samples = 0
        self._unstable_before = 0
        self.reset()

    # ---- construction -------------------------------------------------------------------

    def _spawn_pose(self) -> tuple[np.ndarray, np.ndarray]:
        spawn = self.config.spawn
        yaw = spawn.yaw_rad
        # The wheels rest on the highest terrain point under them (and under the base).
        offsets = np.array([[0.0, 0.0], [0.0, 0.2], [0.0, -0.2]])
        c, s = np.cos(yaw), np.sin(yaw)
        xs = spawn.x_m + c * offsets[:, 0] - s * offsets[:, 1]
        ys = spawn.y_m + s * offsets[:, 0] + c * offsets[:, 1]
        ground = float(np.max(self.terrain.height_at(xs, ys)))
        z = ground + self.robot.default_base_height_m + spawn.clearance_m
        # Intrinsic z-y-x (yaw, then pitch, then roll), as in ROS RPY.
        orientation = quat_multiply(quat_multiply(
            quat_from_yaw(yaw), quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), spawn.pitch_rad)),
            quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), spawn.roll_rad))
        return np.array([spawn.x_m, spawn.y_m, z]), orientation

    def _build_model(self) -> mujoco.MjModel:
        spec = build_twin_spec(self.terrain, self.robot.model_path)
        if self.config.fixed_base:
            base = spec.body("base")
            spec.delete(spec.joint("root"))
            for key in list(spec.keys):
                spec.delete(key)  # its qpos has the free joint's 7 numbers
            base.pos = self.spawn_position_m.tolist()
            base.quat = self.spawn_orientation_wxyz.tolist()
        model = spec.compile()
        if self.config.friction is not None:
            model.geom_friction[:, 0] = self.config.friction
        return model

    def _index_model(self) -> None:
        model, robot = self.model, self.robot
        names = [model.actuator(i).name for i in range(model.nu)]
        if tuple(names) != robot.joint_names:
            raise RuntimeError(f"model actuators {names} differ from the robot's joints "
                               f"{list(robot.joint_names)}")
        gain = model.actuator_gainprm[:, 0].copy()
        kv = -model.actuator_biasprm[:, 2].copy()
        kp_model = np.where(robot.is_position_joint, gain, 0.0)
        if not (np.allclose(kp_model, robot.kp) and np.allclose(kv, robot.kd)):
            raise RuntimeError(f"model gains kp={kp_model}, kd={kv} differ from the robot spec "
                               f"kp={robot.kp}, kd={robot.kd}")
        if not np.allclose(model.actuator_forcerange[:, 1], robot.torque_limit_nm):
            raise RuntimeError("model forcerange differs from the robot's torque limits")
        model.actuator_ctrllimited[:] = 0
        joint_ids = [model.joint(name).id for name in robot.joint_names]
        self._qpos_index = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self._qvel_index = np.array([model.jnt_dofadr[j] for j in joint_ids])
        self._has_free_base = not self.config.fixed_base
        self._base_body = model.body("base").id

        def sensor_slice(name: str) -> slice:
            sensor = model.sensor(name)
            return slice(int(sensor.adr[0]), int(sensor.adr[0] + sensor.dim[0]))

        self._gyro = sensor_slice("imu_gyro")
        self._accel = sensor_slice("imu_accel")
        self._quat = sensor_slice("imu_quat")
        self._wheel_geoms = [model.geom(name).id for name in WHEEL_GEOMS]

    # ---- episode ------------------------------------------------------------------------

    @property
    def time_ns(self) -> int:
        return self.step_count * self.physics_dt_ns

    @property
    def time_s(self) -> float:
        return self.time_ns * 1e-9

    @property
    def episode_time_s(self) -> float:
        return (self.step_count - self.episode_start_step) * self.physics_dt_ns * 1e-9

    @property
    def episode_start_ns(self) -> int:
        return self.episode_start_step * self.physics_dt_ns

    @property
    def control_period_ns(self) -> int:
        return self.samples_per_period * self.steps_per_sample * self.physics_dt_ns

    def reset(self) -> None:
        """Restart the episode: spawn pose, default joint angles, at rest, motors in damping."""
        model, data = self.model, self.data
        self._unstable_before += self._physics_instabilities_now()
        mujoco.mj_resetData(model, data)
        if self._has_free_base:
            data.qpos[0:3] = self.spawn_position_m
            data.qpos[3:7] = self.spawn_orientation_wxyz
        data.qpos[self._qpos_index] = self.robot.default_position_rad
        data.qvel[:] = 0.0
        self.watchdog.reset()
        self.base_held = self._has_free_base and self.config.spawn.hold_until_active_command
        self._law_command: object = ()  # no command turned into a law yet
        damping = motor_law(None, self.robot)
        self._pending = collections.deque([damping] * self.latency_steps)
        self._applied_law: MotorLaw | None = None
        self._apply_law(damping)
        self._gyro_bias = (np.asarray(self.config.imu.gyro_bias_rad_s)
                           + self._noise_rng.normal(0.0, self.config.imu.gyro_bias_random_std_rad_s, 3))
        self._accel_bias = (np.asarray(self.config.imu.accel_bias_m_s2)
                            + self._noise_rng.normal(0.0, self.config.imu.accel_bias_random_std_m_s2, 3))
        self.episode += 1
        self.episode_start_step = self.step_count
        self._next_push_step = self._draw_push_step()
        mujoco.mj_forward(model, data)

    def _draw_push_step(self) -> int | None:
        pushes = self.config.pushes
        if not pushes.enabled or self.config.fixed_base:
            return None
        interval_s = self._push_rng.uniform(pushes.interval_min_s, pushes.interval_max_s)
        return self.step_count + max(1, int(round(interval_s * 1e9 / self.physics_dt_ns)))

    # ---- commands -----------------------------------------------------------------------

    def submit(self, names, position, velocity, effort) -> JointCommand:
        """Parse and accept a by-name command (counted); raises CommandRejected (counted)."""
        try:
            command = parse_joint_command(names, position, velocity, effort, self.robot)
        except CommandRejected as error:
            self.counters.reject(error)
            raise
        self.submit_command(command)
        return command

    def submit_command(self, command: JointCommand) -> None:
        """Accept an already validated command at the current sim time."""
        self.counters.count(command)
        self.watchdog.accept(command, self.time_s)
        if self.base_held and not command.is_damping:
            self.base_held = False  # released: the controller has taken over

    @property
    def in_damping(self) -> bool:
        return self.watchdog.in_damping

    def _apply_law(self, law: MotorLaw) -> None:
        if law is self._applied_law:
            return
        model = self.model
        model.actuator_gainprm[:, 0] = law.gain
        model.actuator_biasprm[:, 1] = law.bias_position
        model.actuator_biasprm[:, 2] = law.bias_velocity
        self.data.ctrl[:] = law.setpoint
        self._applied_law = law

    def _current_law(self) -> MotorLaw:
        command = self.watchdog.active(self.time_s)
        if command is not self._law_command or self._law is None:
            self._law = motor_law(command, self.robot)
            self._law_command = command
        return self._law

    # ---- stepping -----------------------------------------------------------------------

    def _physics_step(self) -> None:
        law = self._current_law()
        if self.latency_steps:
            self._pending.append(law)
            law = self._pending.popleft()
        self._apply_law(law)
        if self._next_push_step is not None and self.step_count >= self._next_push_step:
            self._push()
        mujoco.mj_step(self.model, self.data)
        if self.base_held:
            self._hold_base()
        self.step_count += 1

    def _hold_base(self) -> None:
        data = self.data
        data.qpos[0:3] = self.spawn_position_m
        data.qpos[3:7] = self.spawn_orientation_wxyz
        data.qvel[0:6] = 0.0

    def _push(self) -> None:
        speed = self._push_rng.uniform(0.0, self.config.pushes.max_speed_m_s)
        direction = self._push_rng.uniform(-np.pi, np.pi)
        self.data.qvel[0] += speed * np.cos(direction)
        self.data.qvel[1] += speed * np.sin(direction)
        self.pushes += 1
        self._next_push_step = self._draw_push_step()

    def advance_sensor_period(self) -> None:
        """Advance the physics by one sensor period (call :meth:`sample` after it)."""
        for _ in range(self.steps_per_sample):
            self._physics_step()

    def step_period(self) -> list[SensorSample]:
        """Advance one control period; returns its sensor samples after the start, the last
        being the next period's start."""
        samples = []
        for _ in range(self.samples_per_period):
            self.advance_sensor_period()
            samples.append(self.sample())
        return samples

    def sample(self) -> SensorSample:
        """The sensors now (recomputes the model's derived quantities for the current state)."""
        model, data, imu = self.model, self.data, self.config.imu
        mujoco.mj_forward(model, data)
        rng = self._noise_rng
        sensordata = data.sensordata
        quat = sensordata[self._quat].copy()
        if imu.orientation_noise_std_rad > 0:
            rotation = rng.normal(0.0, imu.orientation_noise_std_rad, 3)
            angle = float(np.linalg.norm(rotation))
            if angle > 0:
                quat = quat_multiply(quat, quat_from_axis_angle(rotation, angle))
        gyro = sensordata[self._gyro] + self._gyro_bias
        if imu.gyro_noise_std_rad_s > 0:
            gyro = gyro + rng.normal(0.0, imu.gyro_noise_std_rad_s, 3)
        accel = sensordata[self._accel] + self._accel_bias
        if imu.accel_noise_std_m_s2 > 0:
            accel = accel + rng.normal(0.0, imu.accel_noise_std_m_s2, 3)
        velocity = data.qvel[self._qvel_index]
        if np.any(np.abs(velocity) > self.robot.speed_limit_rad_s):
            self.overspeed_samples += 1
        steps_per_period = self.samples_per_period * self.steps_per_sample
        period_start = (self.step_count - self.episode_start_step) % steps_per_period == 0
        return SensorSample(
            stamp_ns=self.time_ns, orientation_wxyz=quat, angular_velocity_rad_s=gyro,
            linear_acceleration_m_s2=accel, joint_position_rad=data.qpos[self._qpos_index],
            joint_velocity_rad_s=velocity, joint_effort_nm=data.actuator_force.copy(),
            period_start=period_start,
        )

    # ---- ground truth (simulation only) ---------------------------------------------------

    def ground_truth(self) -> GroundTruth:
        """Base pose/twist and wheel contact forces as of the last :meth:`sample`."""
        data = self.data
        position = data.xpos[self._base_body].copy()
        orientation = data.xquat[self._base_body].copy()
        if self._has_free_base:
            linear = quat_rotate_inverse(orientation, data.qvel[0:3])
            angular = data.qvel[3:6].copy()
        else:
            linear, angular = np.zeros(3), np.zeros(3)
        return GroundTruth(stamp_ns=self.time_ns, position_m=position,
                           orientation_wxyz=orientation, linear_velocity_m_s=linear,
                           angular_velocity_rad_s=angular,
                           wheel_contact_force_n=self.wheel_contact_forces())

    def wheel_contact_forces(self) -> np.ndarray:
        model, data = self.model, self.data
        forces = np.zeros(6)
        local = np.zeros(6)
        for index in range(data.ncon):
            contact = data.contact[index]
            for slot, geom in enumerate(self._wheel_geoms):
                if geom not in (contact.geom1, contact.geom2):
                    continue
                mujoco.mj_contactForce(model, data, index, local)
                # Contact frame rows: normal (geom1 -> geom2) and tangents; the force acts on
                # geom2, so flip it for a wheel that is geom1.
                world = contact.frame.reshape(3, 3).T @ local[:3]
                forces[3 * slot:3 * slot + 3] += world if contact.geom2 == geom else -world
        return forces

    def terrain_description(self) -> str:
        return json.dumps({
            **self.terrain.description(), "seed": self.config.seed,
            "spawn": {"position_m": self.spawn_position_m.tolist(),
                      "orientation_wxyz": self.spawn_orientation_wxyz.tolist()},
            "friction": self.config.friction, "fixed_base": self.config.fixed_base,
            "episode": self.episode,
        }, sort_keys=True)

    def _physics_instabilities_now(self) -> int:
        """MuJoCo's own count of NaN/huge states this episode (it resets the state on each)."""
        warnings = self.data.warning
        return int(warnings[mujoco.mjtWarning.mjWARN_BADQPOS].number
                   + warnings[mujoco.mjtWarning.mjWARN_BADQVEL].number
                   + warnings[mujoco.mjtWarning.mjWARN_BADQACC].number)

    @property
    def physics_instabilities(self) -> int:
        return self._unstable_before + self._physics_instabilities_now()

    def status(self) -> dict:
        return {**self.counters.as_dict(), "in_damping": self.in_damping,
                "base_held": self.base_held, "episode": self.episode, "pushes": self.pushes,
                "overspeed_samples": self.overspeed_samples,
                "physics_instabilities": self.physics_instabilities, "sim_time_s": self.time_s}
