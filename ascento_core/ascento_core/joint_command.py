"""Joint commands as the motors see them: parsing, validation, clamping, timeout (no rclpy, no MuJoCo).

Shared by every motor side of the robot interface (the simulated robot, the CAN motor driver) so
that a ``joint_commands`` message means the same everywhere (``docs/interfaces.md``, "Joint
command"). Arrays are in the robot's joint order (``ascento_core.robot``); gains never travel in a
command, they come from the robot model:

    tau = kp * (position - q) + kd * (velocity - qd) + effort      (clamped to the torque limit)

``position is None`` is the damping command (kp dropped on every joint: ``tau = kd * (velocity -
qd) + effort``). The command timeout of :class:`CommandWatchdog` is harder: ``tau = -damping_kd *
qd`` (see :func:`motor_law`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ascento_core.robot import RobotSpec

REJECT_REASONS = ("non_finite", "bad_length", "unknown_joint", "duplicate_joint", "missing_joint")


class CommandRejected(ValueError):
    """A command the motors must not execute; ``reason`` is one of :data:`REJECT_REASONS`."""

    def __init__(self, reason: str, detail: str):
        if reason not in REJECT_REASONS:
            raise ValueError(f"unknown reject reason {reason!r}")
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


@dataclass(frozen=True)
class JointCommand:
    """One validated command in joint order. ``position_rad`` None = damping command (kp dropped)."""

    position_rad: np.ndarray | None
    velocity_rad_s: np.ndarray
    effort_nm: np.ndarray
    clamped_position: int = 0  # how many position targets were clamped into the joint range
    clamped_velocity: int = 0  # how many velocity targets were clamped to the speed limit

    @property
    def is_damping(self) -> bool:
        return self.position_rad is None

    @classmethod
    def damping(cls, robot: RobotSpec) -> "JointCommand":
        zeros = np.zeros(robot.num_joints)
        return cls(position_rad=None, velocity_rad_s=zeros, effort_nm=zeros.copy())

    @classmethod
    def hold(cls, robot: RobotSpec, position_rad: np.ndarray | None = None,
             velocity_rad_s: np.ndarray | None = None) -> "JointCommand":
        """Position targets (default pose unless given) with optional velocity targets."""
        n = robot.num_joints
        position = robot.default_position_rad if position_rad is None else position_rad
        velocity = np.zeros(n) if velocity_rad_s is None else velocity_rad_s
        return cls(position_rad=np.array(position, dtype=np.float64),
                   velocity_rad_s=np.array(velocity, dtype=np.float64), effort_nm=np.zeros(n))


@dataclass
class CommandCounters:
    """What happened to the commands a motor side received (published in diagnostics)."""

    accepted: int = 0
    rejected: dict = field(default_factory=lambda: {reason: 0 for reason in REJECT_REASONS})
    clamped_position: int = 0
    clamped_velocity: int = 0
    timeouts: int = 0  # transitions into damping because no valid command came in time

    def count(self, command: JointCommand) -> None:
        self.accepted += 1
        self.clamped_position += command.clamped_position
        self.clamped_velocity += command.clamped_velocity

    def reject(self, error: CommandRejected) -> None:
        self.rejected[error.reason] += 1

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())

    def as_dict(self) -> dict:
        return {"accepted": self.accepted, "rejected_total": self.rejected_total,
                **{f"rejected_{reason}": n for reason, n in self.rejected.items()},
                "clamped_position": self.clamped_position,
                "clamped_velocity": self.clamped_velocity, "timeouts": self.timeouts}


class _JointOrder:
    """Name list -> permutation into joint order, cached (commands repeat the same names)."""

    def __init__(self, robot: RobotSpec):
        self._index = {name: i for i, name in enumerate(robot.joint_names)}
        self._names = robot.joint_names
        self._cache: dict[tuple[str, ...], np.ndarray] = {}

    def permutation(self, names: Sequence[str]) -> np.ndarray:
        key = tuple(names)
        found = self._cache.get(key)
        if found is not None:
            return found
        seen: set[str] = set()
        for name in key:
            if name not in self._index:
                raise CommandRejected("unknown_joint",
                                      f"joint '{name}' unknown; known: {list(self._names)}")
            if name in seen:
                raise CommandRejected("duplicate_joint", f"joint '{name}' given twice")
            seen.add(name)
        missing = [name for name in self._names if name not in seen]
        if missing:
            raise CommandRejected("missing_joint", f"joints {missing} missing from the command")
        # order[i] = index in the message of joint i
        order = np.array([key.index(name) for name in self._names], dtype=np.intp)
        if len(self._cache) < 64:
            self._cache[key] = order
        return order


_ORDERS: dict[int, _JointOrder] = {}


def _joint_order(robot: RobotSpec) -> _JointOrder:
    order = _ORDERS.get(id(robot))
    if order is None or order._names != robot.joint_names:
        order = _ORDERS[id(robot)] = _JointOrder(robot)
    return order


def _field(values, name: str, n: int, allow_empty: bool) -> np.ndarray | None:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise CommandRejected("bad_length", f"{name} must be a flat list, got shape {array.shape}")
    if array.size == 0:
        if allow_empty:
            return None
    if array.size != n:
        raise CommandRejected("bad_length", f"{name} has {array.size} entries, expected 0 or {n}")
    if not np.isfinite(array).all():
        bad = [i for i, v in enumerate(array) if not math.isfinite(v)]
        raise CommandRejected("non_finite", f"{name}[{bad[0]}] is {array[bad[0]]}")
    return array


def parse_joint_command(names: Sequence[str], position, velocity, effort,
                        robot: RobotSpec) -> JointCommand:
    """Validate a by-name command (as in sensor_msgs/JointState) into joint order.

    Raises :class:`CommandRejected` (reason in :data:`REJECT_REASONS`). Position targets outside
    the joint range and speeds above the motor limit are clamped; the command says how many.
    """
    n = robot.num_joints
    if len(names) != n:
        # Decide between a length problem and a name problem with the names themselves.
        _joint_order(robot).permutation(names)  # raises unknown/duplicate/missing
        raise CommandRejected("bad_length", f"{len(names)} names, expected {n}")  # pragma: no cover
    position_array = _field(position, "position", n, allow_empty=True)
    velocity_array = _field(velocity, "velocity", n, allow_empty=True)
    effort_array = _field(effort, "effort", n, allow_empty=True)
    order = _joint_order(robot).permutation(names)

    clamped_position = 0
    if position_array is not None:
        position_array = position_array[order]
        low, high = robot.position_lower_rad, robot.position_upper_rad
        outside = (position_array < low) | (position_array > high)
        clamped_position = int(outside.sum())
        if clamped_position:
            position_array = np.clip(position_array, low, high)
    if velocity_array is None:
        velocity_array = np.zeros(n)
        clamped_velocity = 0
    else:
        velocity_array = velocity_array[order]
        limit = robot.speed_limit_rad_s
        over = np.abs(velocity_array) > limit
        clamped_velocity = int(over.sum())
        if clamped_velocity:
            velocity_array = np.clip(velocity_array, -limit, limit)
    effort_array = np.zeros(n) if effort_array is None else effort_array[order]
    return JointCommand(position_rad=position_array, velocity_rad_s=velocity_array,
                        effort_nm=effort_array, clamped_position=clamped_position,
                        clamped_velocity=clamped_velocity)


def to_message_fields(command: JointCommand, robot: RobotSpec) -> dict:
    """The sensor_msgs/JointState fields (name, position, velocity, effort) of ``command``."""
    return {
        "name": list(robot.joint_names),
        "position": [] if command.position_rad is None else command.position_rad.tolist(),
        "velocity": command.velocity_rad_s.tolist(),
        "effort": command.effort_nm.tolist(),
    }


@dataclass(frozen=True)
class MotorLaw:
    """Per joint ``tau = gain * setpoint + bias_position * q + bias_velocity * qd`` (before the
    torque limit): the affine form every motor side evaluates (MuJoCo's general actuator, a CAN
    motor's MIT-mode fields after a change of variables)."""

    gain: np.ndarray
    bias_position: np.ndarray
    bias_velocity: np.ndarray
    setpoint: np.ndarray

    def torque(self, q: np.ndarray, qd: np.ndarray, torque_limit_nm: np.ndarray) -> np.ndarray:
        raw = self.gain * self.setpoint + self.bias_position * q + self.bias_velocity * qd
        return np.clip(raw, -torque_limit_nm, torque_limit_nm)


def motor_law(command: JointCommand | None, robot: RobotSpec) -> MotorLaw:
    """The motor law for ``command``; ``None`` = timeout damping (``tau = -damping_kd * qd``).

    PD joints: setpoint = p + (kd*v + effort)/kp; velocity joints and the damping command:
    setpoint = v + effort/kd. Identical to the torque formula in the module docstring.
    """
    kp, kd = robot.kp, robot.kd
    if command is None:
        damping = robot.damping_kd
        return MotorLaw(gain=damping.copy(), bias_position=np.zeros_like(kp),
                        bias_velocity=-damping, setpoint=np.zeros_like(kp))
    if np.any(kd <= 0):
        raise ValueError("every motor needs kd > 0 in the robot model")
    use_position = (kp > 0) if command.position_rad is not None else np.zeros(len(kp), bool)
    safe_kp = np.where(use_position, kp, 1.0)
    position = command.position_rad if command.position_rad is not None else np.zeros(len(kp))
    pd_setpoint = position + (kd * command.velocity_rad_s + command.effort_nm) / safe_kp
    velocity_setpoint = command.velocity_rad_s + command.effort_nm / kd
    return MotorLaw(
        gain=np.where(use_position, kp, kd),
        bias_position=np.where(use_position, -kp, 0.0),
        bias_velocity=-kd.copy(),
        setpoint=np.where(use_position, pd_setpoint, velocity_setpoint),
    )


class CommandWatchdog:
    """Timeout -> damping, latched until the next valid command, on a caller-provided clock.

    Before the first command the motors are in damping too (nothing to execute yet).
    """

    def __init__(self, timeout_s: float, counters: CommandCounters | None = None):
        if not timeout_s > 0:
            raise ValueError(f"command timeout must be > 0 s, got {timeout_s}")
        self.timeout_s = timeout_s
        self.counters = counters if counters is not None else CommandCounters()
        self._command: JointCommand | None = None
        self._received_s = -math.inf
        self._timed_out = True

    def accept(self, command: JointCommand, now_s: float) -> None:
        self._command = command
        self._received_s = now_s
        self._timed_out = False

    def reset(self) -> None:
        """Back to damping until the next command (episode restart); not counted as a timeout."""
        self._command = None
        self._received_s = -math.inf
        self._timed_out = True

    def active(self, now_s: float) -> JointCommand | None:
        """The command to execute at ``now_s``, or None for timeout damping."""
        # The tolerance keeps "exactly the timeout" on the holding side despite float sums.
        if not self._timed_out and now_s - self._received_s > self.timeout_s + 1e-9:
            self._timed_out = True
            self._command = None
            self.counters.timeouts += 1
        return self._command

    @property
    def in_damping(self) -> bool:
        return self._timed_out

    @property
    def last_received_s(self) -> float:
        return self._received_s
