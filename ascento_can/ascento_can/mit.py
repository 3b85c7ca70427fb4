"""MIT ("Mini Cheetah") servo-mode CAN frames: T-Motor/CubeMars AK series and bgkatz firmware.

Command (host -> motor, standard id = motor id, 8 bytes, big-endian bit fields):
p 16 bit | v 12 bit | kp 12 bit | kd 12 bit | t 12 bit.
Reply (motor -> host, 6 bytes on bgkatz firmware, 8 on CubeMars):
id | p 16 bit | v 12 bit | i/torque 12 bit | [temperature degC | error code].

Conversions truncate like the firmware (``float_to_uint``). Every field of a real command is
kept at or below 2**bits - 2 so that a command can never equal a special frame (all 0xFF ...).
Ranges differ per motor model and firmware; they come from ``MotorLimits``.
"""
from __future__ import annotations

from dataclasses import dataclass

ENTER_MOTOR_MODE = bytes([0xFF] * 7 + [0xFC])
EXIT_MOTOR_MODE = bytes([0xFF] * 7 + [0xFD])
SET_ZERO = bytes([0xFF] * 7 + [0xFE])
SPECIAL_FRAMES = {ENTER_MOTOR_MODE: "enter", EXIT_MOTOR_MODE: "exit", SET_ZERO: "zero"}

ERROR_CODES = {0: "none", 1: "over_temperature", 2: "over_current", 3: "over_voltage",
               4: "under_voltage", 5: "encoder", 6: "phase_current_imbalance"}


@dataclass(frozen=True)
class MotorLimits:
    """Field ranges of one motor model (rad, rad/s, Nm/rad, Nm s/rad, Nm)."""

    position_rad: float = 12.5
    velocity_rad_s: float = 50.0
    torque_nm: float = 65.0
    kp_max: float = 500.0
    kd_max: float = 5.0


# CubeMars table (shared/notes/CAN_MIT_PROTOCOL.md): velocity / torque per model.
MOTOR_MODELS = {
    "AK10-9": MotorLimits(velocity_rad_s=50.0, torque_nm=65.0),
    "AK60-6": MotorLimits(velocity_rad_s=45.0, torque_nm=15.0),
    "AK70-10": MotorLimits(velocity_rad_s=50.0, torque_nm=25.0),
    "AK80-6": MotorLimits(velocity_rad_s=76.0, torque_nm=12.0),
    "AK80-9": MotorLimits(velocity_rad_s=50.0, torque_nm=18.0),
    "AK80-64": MotorLimits(velocity_rad_s=8.0, torque_nm=144.0),
}


def float_to_uint(x: float, lo: float, hi: float, bits: int) -> int:
    """Firmware conversion: clamp into [lo, hi], scale, truncate."""
    x = min(max(x, lo), hi)
    return int((x - lo) * ((1 << bits) - 1) / (hi - lo))


def uint_to_float(u: int, lo: float, hi: float, bits: int) -> float:
    return u * (hi - lo) / ((1 << bits) - 1) + lo


def lsb(lo: float, hi: float, bits: int) -> float:
    """One step of a field: the tolerance to compare encoded values with."""
    return (hi - lo) / ((1 << bits) - 1)


@dataclass(frozen=True)
class MitCommand:
    position_rad: float
    velocity_rad_s: float
    kp: float
    kd: float
    torque_nm: float


@dataclass(frozen=True)
class MitReply:
    motor_id: int
    position_rad: float
    velocity_rad_s: float
    torque_nm: float
    temperature_c: int | None
    error_code: int | None

    @property
    def error(self) -> str | None:
        if self.error_code in (None, 0):
            return None
        return ERROR_CODES.get(self.error_code, f"code_{self.error_code}")


def _field(x: float, lo: float, hi: float, bits: int) -> int:
    return min(float_to_uint(x, lo, hi, bits), (1 << bits) - 2)


def encode_command(cmd: MitCommand, limits: MotorLimits) -> bytes:
    p = _field(cmd.position_rad, -limits.position_rad, limits.position_rad, 16)
    v = _field(cmd.velocity_rad_s, -limits.velocity_rad_s, limits.velocity_rad_s, 12)
    kp = _field(cmd.kp, 0.0, limits.kp_max, 12)
    kd = _field(cmd.kd, 0.0, limits.kd_max, 12)
    t = _field(cmd.torque_nm, -limits.torque_nm, limits.torque_nm, 12)
    return bytes([
        p >> 8, p & 0xFF,
        v >> 4, ((v & 0xF) << 4) | (kp >> 8),
        kp & 0xFF,
        kd >> 4, ((kd & 0xF) << 4) | (t >> 8),
        t & 0xFF,
    ])


def decode_command(data: bytes, limits: MotorLimits) -> MitCommand:
    """The motor's side of ``encode_command`` (used by the emulator)."""
    if len(data) != 8:
        raise ValueError(f"MIT command must be 8 bytes, got {len(data)}")
    p = (data[0] << 8) | data[1]
    v = (data[2] << 4) | (data[3] >> 4)
    kp = ((data[3] & 0xF) << 8) | data[4]
    kd = (data[5] << 4) | (data[6] >> 4)
    t = ((data[6] & 0xF) << 8) | data[7]
    return MitCommand(
        position_rad=uint_to_float(p, -limits.position_rad, limits.position_rad, 16),
        velocity_rad_s=uint_to_float(v, -limits.velocity_rad_s, limits.velocity_rad_s, 12),
        kp=uint_to_float(kp, 0.0, limits.kp_max, 12),
        kd=uint_to_float(kd, 0.0, limits.kd_max, 12),
        torque_nm=uint_to_float(t, -limits.torque_nm, limits.torque_nm, 12),
    )


def encode_reply(reply: MitReply, limits: MotorLimits, length: int = 8) -> bytes:
    p = float_to_uint(reply.position_rad, -limits.position_rad, limits.position_rad, 16)
    v = float_to_uint(reply.velocity_rad_s, -limits.velocity_rad_s, limits.velocity_rad_s, 12)
    i = float_to_uint(reply.torque_nm, -limits.torque_nm, limits.torque_nm, 12)
    body = [reply.motor_id & 0xFF, p >> 8, p & 0xFF, v >> 4, ((v & 0xF) << 4) | (i >> 8), i & 0xFF]
    if length == 8:
        body += [(reply.temperature_c or 0) & 0xFF, (reply.error_code or 0) & 0xFF]
    elif length != 6:
        raise ValueError("reply length must be 6 or 8")
    return bytes(body)


def decode_reply(data: bytes, limits: MotorLimits) -> MitReply:
    if len(data) not in (6, 8):
        raise ValueError(f"MIT reply must be 6 or 8 bytes, got {len(data)}")
    p = (data[1] << 8) | data[2]
    v = (data[3] << 4) | (data[4] >> 4)
    i = ((data[4] & 0xF) << 8) | data[5]
    return MitReply(
        motor_id=data[0],
        position_rad=uint_to_float(p, -limits.position_rad, limits.position_rad, 16),
        velocity_rad_s=uint_to_float(v, -limits.velocity_rad_s, limits.velocity_rad_s, 12),
        torque_nm=uint_to_float(i, -limits.torque_nm, limits.torque_nm, 12),
        temperature_c=data[6] if len(data) == 8 else None,
        error_code=data[7] if len(data) == 8 else None,
    )
