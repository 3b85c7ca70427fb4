"""Deployment side of the actor observation, driven by the contract alone.

Messages never reach this module: the node turns ``Imu``/``JointState``/teleop messages into the
small dataclasses below, in the contract's joint order. The vector itself is assembled by
``ascento_core.observation`` (the function training uses), with the contract's terms, order and
scales; this module only reconstructs the physical inputs the robot can measure:

- angular velocity and projected gravity from the IMU, rotated by its mounting rotation into
  the base frame; without an IMU orientation, gravity from the accelerometer (fallback);
- joint positions of ``position_joint_names`` minus the contract's default pose;
- all joint velocities as the position change over the last control period divided by the time
  between the two samples (the paper's robot), or the measured ones;
- the last action from memory; goal, heading, height and stair mode from teleop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ascento_core.contract import KNOWN_TERMS, PolicyContract
from ascento_core.math3d import quat_rotate, yaw_from_quat
from ascento_core.observation import ActorObservationInputs, assemble, clip_norm, raw_terms


@dataclass
class ImuSample:
    stamp_s: float
    orientation_wxyz: np.ndarray | None  # world -> imu_link; None when the IMU reports none
    angular_velocity_rad_s: np.ndarray  # (3,) imu_link frame
    linear_acceleration_m_s2: np.ndarray  # (3,) specific force, imu_link frame


@dataclass
class JointSample:
    stamp_s: float
    position_rad: np.ndarray  # (n,) contract joint order
    velocity_rad_s: np.ndarray  # (n,) contract joint order (NaN where not reported)


@dataclass
class TeleopCommand:
    goal_xy_m: np.ndarray = field(default_factory=lambda: np.zeros(2))  # base_yaw frame
    heading_error_rad: float = 0.0
    height_command_m: float | None = None  # None: the robot's default base height
    stair_mode: bool = False


class ObservationError(ValueError):
    """An input the observation cannot be built from (NaN/Inf, no orientation when refused)."""


@dataclass
class ObservationCounters:
    height_command_clamped: int = 0
    goal_direction_clipped: int = 0
    orientation_fallback_used: int = 0
    velocity_first_sample: int = 0


def conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]], dtype=np.float64)


def _quat_product(a, b) -> np.ndarray:
    """a * b for single quaternions (w, x, y, z), in plain floats: the 50 Hz path is per sample
    and numpy's batched helpers cost more in call overhead than in arithmetic here."""
    aw, ax, ay, az = (float(v) for v in a)
    bw, bx, by, bz = (float(v) for v in b)
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def rotation_matrix(q) -> np.ndarray:
    """The rotation matrix of unit quaternion q (w, x, y, z): v_parent = R @ v_child."""
    return np.stack([quat_rotate(np.asarray(q, dtype=np.float64), e) for e in np.eye(3)], axis=1)


class ObservationBuilder:
    def __init__(self, contract: PolicyContract, *, default_height_m: float,
                 imu_mounting_wxyz=(1.0, 0.0, 0.0, 0.0), orientation_fallback: str = "accelerometer",
                 joint_velocity_source: str = "contract"):
        self.contract = contract
        self.terms = list(contract.observation_terms)
        self.term_names = [t.name for t in self.terms]
        joints = list(contract.joint_names)
        self._position_index = np.array([joints.index(j) for j in contract.position_joint_names],
                                        dtype=int)
        self._default_pose = np.array([contract.default_joint_positions_rad[j]
                                       for j in contract.position_joint_names])
        self._mount = np.asarray(imu_mounting_wxyz, dtype=np.float64)
        self._mount_inverse = conjugate(self._mount)
        self._mount_matrix = rotation_matrix(self._mount)
        self._mount_is_identity = bool(np.allclose(self._mount, [1.0, 0.0, 0.0, 0.0]))
        if orientation_fallback not in ("accelerometer", "refuse"):
            raise ValueError(f"orientation_fallback {orientation_fallback!r}")
        self.orientation_fallback = orientation_fallback
        source = contract.joint_velocity_source if joint_velocity_source == "contract" \
            else joint_velocity_source
        if source not in ("finite_difference", "measured"):
            raise ValueError(f"joint_velocity_source {joint_velocity_source!r}")
        self.joint_velocity_source = source
        low, high = contract.height_command_range_m
        self.height_range_m = (float(low), float(high))
        self.default_height_m = float(np.clip(default_height_m, low, high))
        self.counters = ObservationCounters()
        self.last_projected_gravity = np.array([0.0, 0.0, -1.0])
        self._previous_joints: JointSample | None = None
        # The 50 Hz path fills one preallocated vector by the contract's slices and scales it once
        # (a fifth of the cost of ``assemble`` on N=1 arrays); ``reference_build`` is the shared
        # training function, and the two are compared at construction: any difference refuses.
        unknown = [n for n in self.term_names if n not in KNOWN_TERMS]
        if unknown:
            raise ValueError(f"observation terms {unknown} have no deployment reconstruction")
        self._slices = [(t.name, start, start + t.size) for t, start in
                        zip(self.terms, np.cumsum([0] + [t.size for t in self.terms[:-1]]))]
        self._scales = np.concatenate([np.full(t.size, float(t.scale)) for t in self.terms])
        self._raw = np.empty(int(self._scales.size))
        self._check_fast_path_equals_reference()

    # -- inputs -------------------------------------------------------------------------------
    def base_orientation(self, imu: ImuSample) -> tuple[np.ndarray, bool]:
        """World -> base quaternion, and whether it came from the accelerometer fallback.

        q_world_base = q_world_imu * q_imu_base. Without an orientation, only the tilt is known:
        gravity in the base frame is minus the specific force's direction; the quaternion returned
        then is the minimal rotation that tilts the world z axis onto it (yaw 0), which is all the
        observation uses (projected gravity).
        """
        if imu.orientation_wxyz is not None:
            if self._mount_is_identity:
                return np.asarray(imu.orientation_wxyz, dtype=np.float64), False
            return _quat_product(imu.orientation_wxyz, self._mount_inverse), False
        if self.orientation_fallback == "refuse":
            raise ObservationError("IMU reports no orientation and imu.orientation_fallback is "
                                   "'refuse'")
        up_base = self._mount_matrix @ np.asarray(imu.linear_acceleration_m_s2, float)
        norm = np.linalg.norm(up_base)
        if not norm > 1e-6:
            raise ObservationError("IMU reports no orientation and zero specific force: no tilt")
        up_base = up_base / norm
        # Rotation taking base vectors to world: it maps up_base onto world z (0, 0, 1).
        axis = np.cross(up_base, [0.0, 0.0, 1.0])
        cos_angle = float(np.clip(up_base[2], -1.0, 1.0))
        sin_half = np.sqrt(max(0.0, (1.0 - cos_angle) / 2.0))
        axis_norm = np.linalg.norm(axis)
        if axis_norm < 1e-12:
            return (np.array([1.0, 0.0, 0.0, 0.0]) if cos_angle > 0
                    else np.array([0.0, 1.0, 0.0, 0.0])), True
        axis = axis / axis_norm
        return np.array([np.sqrt(max(0.0, (1.0 + cos_angle) / 2.0)), *(sin_half * axis)]), True

    def base_angular_velocity(self, imu: ImuSample) -> np.ndarray:
        gyro = np.asarray(imu.angular_velocity_rad_s, dtype=np.float64)
        return gyro if self._mount_is_identity else self._mount_matrix @ gyro

    def joint_velocities(self, joints: JointSample, period_s: float) -> np.ndarray:
        if self.joint_velocity_source == "measured":
            return np.asarray(joints.velocity_rad_s, dtype=np.float64)
        previous = self._previous_joints
        if previous is None:
            # No earlier sample: the robot is taken as still (counted, it happens once per start).
            self.counters.velocity_first_sample += 1
            return np.zeros_like(joints.position_rad, dtype=np.float64)
        dt = joints.stamp_s - previous.stamp_s
        if not dt > 0.0:
            dt = period_s  # the same sample twice (a skipped sensor period): no change measured
        return (np.asarray(joints.position_rad) - previous.position_rad) / dt

    def teleop_terms(self, teleop: TeleopCommand) -> tuple[np.ndarray, float, float, float]:
        goal = np.asarray(teleop.goal_xy_m, dtype=np.float64).reshape(2)
        clip_m = self.contract.goal_direction_clip_m
        if float(goal @ goal) > clip_m * clip_m:
            self.counters.goal_direction_clipped += 1
            goal = clip_norm(goal, clip_m)
        clipped = goal
        height = self.default_height_m if teleop.height_command_m is None else teleop.height_command_m
        low, high = self.height_range_m
        if not low <= height <= high:
            self.counters.height_command_clamped += 1
            height = float(np.clip(height, low, high))
        return clipped, float(teleop.heading_error_rad), float(height), float(bool(teleop.stair_mode))

    # -- the vector ---------------------------------------------------------------------------
    def build(self, imu: ImuSample, joints: JointSample, teleop: TeleopCommand,
              last_action: np.ndarray, period_s: float,
              orientation: tuple[np.ndarray, bool] | None = None) -> np.ndarray:
        """The contract's observation (float32, observation_size) for this tick.

        Call once per control tick: the finite-difference velocity uses the sample of the
        previous call. Raises ObservationError on NaN/Inf inputs. ``orientation``: what
        ``base_orientation(imu)`` returned for this same sample, when the caller already
        computed it this tick (the controller's heading hold at rest); None computes it here.
        """
        inputs_checked = (("imu.angular_velocity", imu.angular_velocity_rad_s),
                          ("imu.linear_acceleration", imu.linear_acceleration_m_s2),
                          ("imu.orientation", imu.orientation_wxyz),
                          ("joint_states.position", joints.position_rad),
                          ("last_action", last_action))
        # One check on the fast path (a sum is finite iff every term is, barring overflow, which
        # only sends a finite tick to the slow path that then finds nothing).
        total = 0.0
        for _, value in inputs_checked:
            if value is not None:
                total += float(np.add.reduce(value, axis=None))  # np.sum's wrapper costs more
        if not math.isfinite(total):
            for what, value in inputs_checked:
                if value is not None and not np.all(np.isfinite(value)):
                    raise ObservationError(f"{what} is not finite: {np.asarray(value).tolist()}")
        quat, fallback = self.base_orientation(imu) if orientation is None else orientation
        if fallback:
            self.counters.orientation_fallback_used += 1
        velocities = self.joint_velocities(joints, period_s)
        if not np.isfinite(velocities).all():
            raise ObservationError(f"joint velocities are not finite: {velocities.tolist()}")
        goal, heading, height, stair = self.teleop_terms(teleop)
        if not np.isfinite(float(goal.sum()) + heading + height):
            raise ObservationError(f"teleop inputs are not finite: goal {goal.tolist()}, "
                                   f"heading {heading}, height {height}")
        values = {
            "base_angular_velocity": self.base_angular_velocity(imu),
            "projected_gravity": projected_gravity_single(quat),
            "goal_direction": goal,
            "heading_error": heading,
            "height_command": height,
            "stair_mode": stair,
            "joint_positions": np.asarray(joints.position_rad)[self._position_index]
            - self._default_pose,
            "joint_velocities": velocities,
            "last_action": last_action,
        }
        self.last_projected_gravity = values["projected_gravity"]
        raw = self._raw
        for name, start, stop in self._slices:
            raw[start:stop] = values[name]
        observation = (raw * self._scales).astype(np.float32)
        self._previous_joints = JointSample(joints.stamp_s, np.array(joints.position_rad, float),
                                            np.array(joints.velocity_rad_s, float))
        return observation

    def reference_build(self, imu: ImuSample, joints: JointSample, teleop: TeleopCommand,
                        last_action: np.ndarray, period_s: float) -> np.ndarray:
        """``build`` through the training code's ``raw_terms`` + ``assemble`` (N = 1), with no
        trace: the definition that the fast path of ``build`` must equal."""
        saved = (self._previous_joints, dict(vars(self.counters)), self.last_projected_gravity)
        try:
            quat, _ = self.base_orientation(imu)
            velocities = self.joint_velocities(joints, period_s)
            goal, heading, height, stair = self.teleop_terms(teleop)
        finally:
            self._previous_joints, counters, self.last_projected_gravity = saved
            vars(self.counters).update(counters)
        inputs = ActorObservationInputs(
            base_angular_velocity=self.base_angular_velocity(imu)[None, :],
            base_quat_wxyz=quat[None, :],
            goal_direction=goal[None, :],
            heading_error=np.array([heading]),
            height_command=np.array([height]),
            stair_mode=np.array([stair]),
            joint_positions=(np.asarray(joints.position_rad)[self._position_index]
                             - self._default_pose)[None, :],
            joint_velocities=velocities[None, :],
            last_action=np.asarray(last_action, dtype=np.float64)[None, :],
        )
        every_term = raw_terms(inputs)
        return assemble({name: every_term[name] for name in self.term_names}, self.terms)[0]

    def _check_fast_path_equals_reference(self) -> None:
        rng = np.random.default_rng(7)
        quat = rng.normal(size=4)
        n = len(self.contract.joint_names)
        imu = ImuSample(1.0, quat / np.linalg.norm(quat), rng.normal(size=3), rng.normal(size=3))
        teleop = TeleopCommand(rng.normal(size=2) * 0.4, 0.3, self.default_height_m, True)
        joints = [JointSample(1.0 + k * 0.02, rng.normal(size=n), rng.normal(size=n))
                  for k in range(2)]
        last_action = rng.normal(size=self.contract.action_size)
        saved = (self._previous_joints, dict(vars(self.counters)), self.last_projected_gravity)
        try:
            self._previous_joints = joints[0]
            reference = self.reference_build(imu, joints[1], teleop, last_action, 0.02)
            fast = self.build(imu, joints[1], teleop, last_action, 0.02)
        finally:
            self._previous_joints, counters, self.last_projected_gravity = saved
            vars(self.counters).update(counters)
        if fast.shape != reference.shape or not np.allclose(fast, reference, rtol=0, atol=1e-6):
            worst = int(np.argmax(np.abs(fast - reference))) if fast.shape == reference.shape else -1
            raise AssertionError(f"observation fast path differs from the training definition "
                                 f"(element {worst}): {fast.tolist()} vs {reference.tolist()}")

    def rehearse(self, imu: ImuSample, joints: JointSample, teleop: TeleopCommand,
                 last_action: np.ndarray, period_s: float) -> np.ndarray | None:
        """``build`` without a trace (previous sample, counters and gravity are restored): run
        just before a deadline, it brings the tick's code and data back into the CPU caches."""
        saved = (self._previous_joints, dict(vars(self.counters)), self.last_projected_gravity)
        try:
            return self.build(imu, joints, teleop, last_action, period_s)
        except ObservationError:
            return None
        finally:
            self._previous_joints, counters, self.last_projected_gravity = saved
            vars(self.counters).update(counters)

    def reset(self) -> None:
        """Forget the previous joint sample (after a gap, a difference would be meaningless)."""
        self._previous_joints = None


def projected_gravity_single(q) -> np.ndarray:
    """``ascento_core.math3d.projected_gravity`` of one unit quaternion (w, x, y, z), in floats:
    the rotation of world (0, 0, -1) into the base frame, written out."""
    w, x, y, z = (float(v) for v in q)
    return np.array([2.0 * (w * y - x * z), -2.0 * (w * x + y * z), 2.0 * (x * x + y * y) - 1.0])


def yaw_single(q) -> float:
    """``ascento_core.math3d.yaw_from_quat`` of one unit quaternion (w, x, y, z), in floats
    (the heading hold's yaw, once per tick at rest)."""
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_rate_rad_s(projected_gravity: np.ndarray, angular_velocity_rad_s: np.ndarray) -> float:
    """Angular velocity about up (world z): -(unit gravity . omega), both in one body frame
    (gravity points down); equals omega_z when upright."""
    g = np.asarray(projected_gravity, dtype=np.float64)
    norm = float(np.linalg.norm(g))
    if norm < 1e-12:
        return float(angular_velocity_rad_s[2])
    return float(-np.dot(g, np.asarray(angular_velocity_rad_s, dtype=np.float64)) / norm)


def tilt_rad(projected_gravity: np.ndarray) -> float:
    """Angle between the base z axis and up, from the projected gravity (0 when upright)."""
    x, y, z = (float(v) for v in projected_gravity)  # plain floats: once per tick, 3 values
    cosine = -z / max(math.sqrt(x * x + y * y + z * z), 1e-12)
    return math.acos(min(1.0, max(-1.0, cosine)))


def heading_error_from_quat(quat_wxyz) -> float:
    """The heading error of a teleop goal orientation (a yaw rotation)."""
    return float(yaw_from_quat(np.asarray(quat_wxyz, dtype=np.float64)))
