"""The CAN motor map, validated against the robot model at startup (errors name the key)."""
from __future__ import annotations

from dataclasses import dataclass

from ascento_core.config import ConfigError, field, in_range, non_negative, one_of, positive
from ascento_core.robot import RobotSpec
from ascento_can.mit import MOTOR_MODELS, MotorLimits


@dataclass
class MotorEntry:
    bus: str = field("can0", "CAN channel the motor is on (one of 'buses')")
    id: int = field(1, "motor CAN id (standard 11-bit)", check=in_range(1, 0x7FF))
    model: str = field("AK10-9", "motor model: field ranges of its MIT frames",
                       check=one_of(*MOTOR_MODELS))
    direction: int = field(1, "+1 or -1: joint angle = direction * motor angle + zero_offset_rad",
                           check=one_of(1, -1))
    zero_offset_rad: float = field(0.0, "joint angle at motor angle 0")


@dataclass
class CanConfig:
    interface: str = field("socketcan", "python-can interface (socketcan on the robot; virtual "
                           "or udp_multicast for tests)")
    buses: list[str] = field(["can0", "can1"], "CAN channels (one per leg leaves room at 500 Hz)")
    host_id: int = field(0, "id the motors reply with (the 'master' id)", check=in_range(0, 0x7FF))
    cycle_rate_hz: float = field(200.0, "command/reply cycles per second",
                                 check=in_range(10.0, 1000.0))
    reply_timeout_s: float = field(0.002, "wait for all replies after sending a cycle",
                                   check=positive)
    max_missed_replies: int = field(5, "consecutive missed replies of one motor that fault all "
                                    "motors into damping", check=positive)
    max_send_errors: int = field(5, "consecutive send errors (e.g. ENOBUFS) that fault the bus",
                                 check=positive)
    command_timeout_s: float = field(0.1, "no valid joint_commands for this long -> damping",
                                     check=positive)
    stop_cycles: int = field(10, "damping cycles sent at start and before exiting motor mode",
                             check=non_negative)
    wheel_position: str = field("unwrap", "the +-12.5 rad position field of a wheel: 'unwrap' "
                                "(firmware wraps) or 'integrate_velocity' (firmware saturates)",
                                check=one_of("unwrap", "integrate_velocity"))
    max_temperature_c: int = field(80, "reply temperature that faults all motors", check=positive)
    motors: dict[str, MotorEntry] = field({}, "joint name -> motor entry (every robot joint)")

    def validate(self) -> str | None:
        if len(set(self.buses)) != len(self.buses):
            return f"buses: duplicate channel in {self.buses}"
        seen = {}
        for joint, motor in self.motors.items():
            if motor.bus not in self.buses:
                return f"motors.{joint}.bus: '{motor.bus}' is not in buses {self.buses}"
            key = (motor.bus, motor.id)
            if key in seen:
                return f"motors.{joint}.id: {motor.id} on {motor.bus} is already {seen[key]}"
            if motor.id == self.host_id:
                return f"motors.{joint}.id: {motor.id} equals host_id"
            seen[key] = joint
        return None


def check_against_robot(config: CanConfig, robot: RobotSpec) -> dict[str, MotorLimits]:
    """Every robot joint has a motor whose ranges can carry the model's gains and limits."""
    names = set(robot.joint_names)
    missing = sorted(names - set(config.motors))
    if missing:
        raise ConfigError(f"motors: no motor for joint(s) {missing}")
    unknown = sorted(set(config.motors) - names)
    if unknown:
        raise ConfigError(f"motors.{unknown[0]}: not a joint of the robot model "
                          f"({list(robot.joint_names)})")
    limits = {}
    for joint in robot.joints:
        motor = config.motors[joint.name]
        model = MOTOR_MODELS[motor.model]
        key = f"motors.{joint.name}.model"
        if joint.torque_limit_nm > model.torque_nm:
            raise ConfigError(f"{key}: {motor.model} carries {model.torque_nm} Nm, the robot model "
                              f"asks {joint.torque_limit_nm} Nm")
        if joint.speed_limit_rad_s > model.velocity_rad_s:
            raise ConfigError(f"{key}: {motor.model} field range {model.velocity_rad_s} rad/s is "
                              f"below the robot's speed limit {joint.speed_limit_rad_s} rad/s")
        if max(joint.kp, joint.damping_kd) > model.kp_max or max(joint.kd, joint.damping_kd) > model.kd_max:
            raise ConfigError(f"{key}: gains kp={joint.kp}, kd={joint.kd} exceed the MIT ranges "
                              f"(kp <= {model.kp_max}, kd <= {model.kd_max})")
        if joint.range_rad is not None:
            for bound in joint.range_rad:
                motor_angle = (bound - motor.zero_offset_rad) * motor.direction
                if abs(motor_angle) >= model.position_rad:
                    raise ConfigError(f"motors.{joint.name}.zero_offset_rad: joint limit {bound} "
                                      f"rad maps outside the +-{model.position_rad} rad field")
        limits[joint.name] = model
    return limits
