"""MIT-mode motors that answer on a CAN bus like the firmware does (bgkatz/CubeMars behaviour).

A protocol peer for tests and bench set-ups (``ascento can-emulate``), not a mock of the driver:
it decodes real frames, obeys enter/exit/zero, runs the MIT law on a 1-DOF rotor and replies
with the encoded state. Faults can be injected: silence (missed replies), error codes,
temperature.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import can

from ascento_can.mit import (
    ENTER_MOTOR_MODE, EXIT_MOTOR_MODE, SET_ZERO, MitCommand, MitReply, MotorLimits,
    decode_command, encode_reply,
)


@dataclass
class EmulatedMotor:
    motor_id: int
    limits: MotorLimits
    inertia_kg_m2: float = 0.02
    damping_nm_s: float = 0.05
    position_rad: float = 0.0
    velocity_rad_s: float = 0.0
    torque_nm: float = 0.0
    motor_mode: bool = False
    silent: bool = False  # injected fault: no replies
    error_code: int = 0
    temperature_c: int = 35
    last_command: MitCommand | None = None
    commands: int = 0
    wraps: bool = True  # position field wraps at +-position_rad (else saturates)

    def step(self, dt: float) -> None:
        command = self.last_command if self.motor_mode else None
        if command is None:
            self.torque_nm = 0.0
        else:
            tau = (command.kp * (command.position_rad - self.position_rad)
                   + command.kd * (command.velocity_rad_s - self.velocity_rad_s) + command.torque_nm)
            self.torque_nm = max(-self.limits.torque_nm, min(self.limits.torque_nm, tau))
        acceleration = (self.torque_nm - self.damping_nm_s * self.velocity_rad_s) / self.inertia_kg_m2
        self.velocity_rad_s += acceleration * dt
        self.position_rad += self.velocity_rad_s * dt

    def reported_position(self) -> float:
        span = 2.0 * self.limits.position_rad
        if self.wraps:
            return (self.position_rad + self.limits.position_rad) % span - self.limits.position_rad
        return max(-self.limits.position_rad, min(self.limits.position_rad, self.position_rad))

    def reply(self) -> MitReply:
        return MitReply(self.motor_id, self.reported_position(), self.velocity_rad_s,
                        self.torque_nm, self.temperature_c, self.error_code)


class MotorBusEmulator:
    """All motors of one bus; ``serve_forever`` in a thread, or ``handle`` frame by frame."""

    def __init__(self, bus: can.BusABC, motors: list[EmulatedMotor], host_id: int = 0,
                 reply_length: int = 8):
        self.bus, self.host_id, self.reply_length = bus, host_id, reply_length
        self.motors = {m.motor_id: m for m in motors}
        self._last_step_s = time.monotonic()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.frames = 0

    def _advance(self) -> None:
        now = time.monotonic()
        dt, self._last_step_s = min(now - self._last_step_s, 0.01), now
        for motor in self.motors.values():
            substeps = max(1, int(dt / 0.0005))
            for _ in range(substeps):
                motor.step(dt / substeps)

    def handle(self, message: can.Message) -> None:
        if message.is_error_frame or message.arbitration_id == self.host_id:
            return  # replies (ours or echoed) are not for motors
        motor = self.motors.get(message.arbitration_id)
        if motor is None or len(message.data) != 8:
            return
        self.frames += 1
        self._advance()
        data = bytes(message.data)
        if data == ENTER_MOTOR_MODE:
            motor.motor_mode = True
        elif data == EXIT_MOTOR_MODE:
            motor.motor_mode, motor.last_command = False, None
        elif data == SET_ZERO:
            motor.position_rad = 0.0
        else:
            motor.last_command = decode_command(data, motor.limits)
            motor.commands += 1
        if not motor.silent:
            self.bus.send(can.Message(arbitration_id=self.host_id, is_extended_id=False,
                                      data=encode_reply(motor.reply(), motor.limits, self.reply_length)))

    def serve_forever(self) -> None:
        while not self._stop.is_set():
            message = self.bus.recv(timeout=0.01)
            if message is not None:
                self.handle(message)

    def start(self) -> "MotorBusEmulator":
        self._thread = threading.Thread(target=self.serve_forever, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
