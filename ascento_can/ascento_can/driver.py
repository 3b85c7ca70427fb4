"""The CAN motor driver core: one cycle = one MIT command to every motor, then their replies.

No rclpy here; buses are python-can ``BusABC`` objects (socketcan on the robot, virtual or
udp_multicast in tests). Safety, after upkie/vulp and moteus practice:
- start: enter motor mode, then ``stop_cycles`` damping cycles before any command is obeyed;
- commands: ``ascento_core.joint_command`` (same parsing and watchdog as the sim); the host's
  watchdog puts every motor in damping (the firmware's own timeout would leave them limp);
- faults: a motor missing ``max_missed_replies`` replies in a row, a reply error code, an
  over-temperature, a bus-off error frame or ``max_send_errors`` failed sends in a row latch a
  fault: every motor is commanded damping until ``reset_fault()``;
- stop: ``stop_cycles`` damping cycles, then exit motor mode.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import can
import numpy as np

from ascento_core.joint_command import CommandCounters, CommandWatchdog, JointCommand
from ascento_core.robot import RobotSpec
from ascento_can.mit import (
    ENTER_MOTOR_MODE, EXIT_MOTOR_MODE, MitCommand, MotorLimits, decode_reply, encode_command,
)
from ascento_can.motor_config import CanConfig, MotorEntry, check_against_robot

CAN_ERR_BUSOFF = 0x00000040  # linux/can/error.h error class bit


@dataclass
class MotorStatus:
    joint: str
    entry: MotorEntry
    limits: MotorLimits
    replies: int = 0
    missed_in_a_row: int = 0
    missed_total: int = 0
    last_error: str | None = None
    temperature_c: int | None = None
    raw_position_rad: float | None = None
    turns_rad: float = 0.0  # unwrapped offset of a wheel


@dataclass
class DriverCounters:
    cycles: int = 0
    send_errors: int = 0
    send_errors_in_a_row: int = 0
    error_frames: int = 0
    foreign_frames: int = 0  # frames on our buses that are neither our replies nor our echoes
    bad_replies: int = 0
    faults: int = 0
    commands: CommandCounters = field(default_factory=CommandCounters)


@dataclass
class JointSnapshot:
    """Joint state in robot joint order (joint frame: direction and zero offset applied)."""

    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    effort_nm: np.ndarray
    fresh: np.ndarray  # which motors replied this cycle


class CanMotorDriver:
    def __init__(self, config: CanConfig, robot: RobotSpec, buses: dict[str, can.BusABC],
                 clock=time.monotonic):
        limits = check_against_robot(config, robot)
        missing = sorted(set(config.buses) - set(buses))
        if missing:
            raise ValueError(f"buses {missing} from the configuration are not open")
        self.config, self.robot, self.buses, self.clock = config, robot, buses, clock
        self.motors = [MotorStatus(j.name, config.motors[j.name], limits[j.name]) for j in robot.joints]
        self._by_bus_id = {(m.entry.bus, m.entry.id): i for i, m in enumerate(self.motors)}
        self.counters = DriverCounters()
        self.watchdog = CommandWatchdog(config.command_timeout_s, self.counters.commands)
        self.fault: str | None = None
        self.started = False
        n = robot.num_joints
        self.state = JointSnapshot(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, bool))
        self._kp, self._kd, self._damping_kd = robot.kp, robot.kd, robot.damping_kd
        self._is_wheel = ~robot.is_position_joint
        self._last_cycle_s: float | None = None

    # -- commands -------------------------------------------------------------------------------
    def accept(self, command: JointCommand, now_s: float) -> None:
        self.watchdog.accept(command, now_s)
        self.counters.commands.count(command)

    def _mit_commands(self, now_s: float) -> list[MitCommand]:
        command = None if (self.fault or not self.started) else self.watchdog.active(now_s)
        out = []
        for i, motor in enumerate(self.motors):
            d = motor.entry.direction
            if command is None:  # timeout, fault or start-up: damped, never limp
                out.append(MitCommand(0.0, 0.0, 0.0, float(self._damping_kd[i]), 0.0))
                continue
            velocity = float(command.velocity_rad_s[i]) * d
            torque = float(command.effort_nm[i]) * d
            if command.position_rad is None or self._kp[i] == 0.0:
                out.append(MitCommand(0.0, velocity, 0.0, float(self._kd[i]), torque))
            else:
                position = (float(command.position_rad[i]) - motor.entry.zero_offset_rad) * d
                out.append(MitCommand(position, velocity, float(self._kp[i]), float(self._kd[i]), torque))
        return out

    # -- bus I/O --------------------------------------------------------------------------------
    def _send(self, bus_name: str, arbitration_id: int, data: bytes) -> bool:
        try:
            self.buses[bus_name].send(can.Message(arbitration_id=arbitration_id, data=data,
                                                  is_extended_id=False), timeout=0.001)
        except can.CanError:
            self.counters.send_errors += 1
            self.counters.send_errors_in_a_row += 1
            if self.counters.send_errors_in_a_row >= self.config.max_send_errors:
                self._set_fault(f"{self.counters.send_errors_in_a_row} CAN sends failed in a row "
                                f"on {bus_name} (transmit buffer full or bus down)")
            return False
        self.counters.send_errors_in_a_row = 0
        return True

    def _receive(self, deadline_s: float, waiting: set[int]) -> None:
        while True:
            remaining = deadline_s - self.clock()
            pending = False
            for bus_name, bus in self.buses.items():
                message = bus.recv(timeout=0.0)
                while message is not None:
                    pending = True
                    self._handle(bus_name, message, waiting)
                    message = bus.recv(timeout=0.0)
            if not waiting or remaining <= 0:
                return
            if not pending:
                time.sleep(min(remaining, 0.0002))

    def _handle(self, bus_name: str, message: can.Message, waiting: set[int]) -> None:
        if message.is_error_frame:
            self.counters.error_frames += 1
            if message.arbitration_id & CAN_ERR_BUSOFF:
                self._set_fault(f"bus-off on {bus_name}")
            return
        if message.arbitration_id != self.config.host_id or len(message.data) < 6:
            self.counters.foreign_frames += 1  # incl. our own commands echoed by udp_multicast
            return
        index = self._by_bus_id.get((bus_name, message.data[0]))
        if index is None:
            self.counters.bad_replies += 1
            return
        motor = self.motors[index]
        reply = decode_reply(bytes(message.data), motor.limits)
        motor.replies += 1
        motor.missed_in_a_row = 0
        motor.temperature_c = reply.temperature_c
        if reply.error is not None:
            motor.last_error = reply.error
            self._set_fault(f"{motor.joint} (id {motor.entry.id}) reports {reply.error}")
        if reply.temperature_c is not None and reply.temperature_c >= self.config.max_temperature_c:
            self._set_fault(f"{motor.joint} at {reply.temperature_c} degC")
        self._update_joint(index, reply)
        waiting.discard(index)

    def _update_joint(self, index: int, reply) -> None:
        motor = self.motors[index]
        d, offset = motor.entry.direction, motor.entry.zero_offset_rad
        raw = reply.position_rad
        if self._is_wheel[index]:
            span = 2.0 * motor.limits.position_rad
            if self.config.wheel_position == "unwrap":
                if motor.raw_position_rad is not None:
                    delta = raw - motor.raw_position_rad
                    if delta > span / 2:
                        motor.turns_rad -= span
                    elif delta < -span / 2:
                        motor.turns_rad += span
                position = d * (raw + motor.turns_rad) + offset
            else:
                period = 1.0 / self.config.cycle_rate_hz
                position = self.state.position_rad[index] + d * reply.velocity_rad_s * period
        else:
            position = d * raw + offset
        motor.raw_position_rad = raw
        self.state.position_rad[index] = position
        self.state.velocity_rad_s[index] = d * reply.velocity_rad_s
        self.state.effort_nm[index] = d * reply.torque_nm
        self.state.fresh[index] = True

    def _set_fault(self, reason: str) -> None:
        if self.fault is None:
            self.fault = reason
            self.counters.faults += 1

    def reset_fault(self) -> None:
        """Clear a latched fault; motors stay damped until the next valid command."""
        self.fault = None
        self.watchdog.reset()
        for motor in self.motors:
            motor.missed_in_a_row = 0

    # -- cycles ---------------------------------------------------------------------------------
    def _special(self, frame: bytes) -> None:
        waiting = set(range(len(self.motors)))
        for motor in self.motors:
            self._send(motor.entry.bus, motor.entry.id, frame)
        self._receive(self.clock() + self.config.reply_timeout_s * 5, waiting)

    def start(self) -> None:
        """Enter motor mode (reads the pose), then damping cycles before obeying commands."""
        self._special(ENTER_MOTOR_MODE)
        for _ in range(self.config.stop_cycles):
            self.cycle()
        self.started = True

    def stop(self) -> None:
        self.started = False
        for _ in range(self.config.stop_cycles):
            self.cycle()
        self._special(EXIT_MOTOR_MODE)

    def cycle(self, now_s: float | None = None) -> JointSnapshot:
        now_s = self.clock() if now_s is None else now_s
        self.counters.cycles += 1
        self.state.fresh[:] = False
        commands = self._mit_commands(now_s)
        waiting = set()
        for index, (motor, command) in enumerate(zip(self.motors, commands)):
            if self._send(motor.entry.bus, motor.entry.id, encode_command(command, motor.limits)):
                waiting.add(index)
        self._receive(self.clock() + self.config.reply_timeout_s, waiting)
        for index in waiting:
            motor = self.motors[index]
            motor.missed_in_a_row += 1
            motor.missed_total += 1
            if motor.missed_in_a_row >= self.config.max_missed_replies:
                self._set_fault(f"{motor.joint} (id {motor.entry.id} on {motor.entry.bus}) "
                                f"missed {motor.missed_in_a_row} replies in a row")
        return self.state

    def diagnostics(self) -> dict:
        c = self.counters
        out = {"fault": self.fault or "", "cycles": c.cycles, "send_errors": c.send_errors,
               "error_frames": c.error_frames, "foreign_frames": c.foreign_frames,
               "bad_replies": c.bad_replies, "faults": c.faults,
               "in_damping": self.fault is not None or self.watchdog.in_damping,
               **c.commands.as_dict()}
        for motor in self.motors:
            out[f"{motor.joint}.replies"] = motor.replies
            out[f"{motor.joint}.missed_total"] = motor.missed_total
            out[f"{motor.joint}.temperature_c"] = motor.temperature_c
            out[f"{motor.joint}.error"] = motor.last_error or ""
        return out


def open_buses(config: CanConfig, **kwargs) -> dict[str, can.BusABC]:
    """Open every configured channel (ignore_config: ~/.canrc must not change the robot)."""
    buses = {}
    try:
        for channel in config.buses:
            buses[channel] = can.Bus(interface=config.interface, channel=channel,
                                     ignore_config=True, **kwargs)
    except Exception:
        for bus in buses.values():
            bus.shutdown()
        raise
    return buses
