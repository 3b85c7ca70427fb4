"""Joystick readers for the two Linux formats, from any file descriptor (device, pipe, socket).

- joystick API (``/dev/input/jsN``): 8-byte ``struct js_event {u32 time_ms; s16 value; u8 type;
  u8 number;}``; type bit 0x01 button, 0x02 axis, 0x80 the initial-state burst sent on open.
- evdev (``/dev/input/eventN``): 24-byte ``struct input_event {struct timeval (2 x s64); u16 type;
  u16 code; s32 value;}`` on 64-bit Linux; EV_KEY buttons and EV_ABS axes, mapped to indexed
  buttons/axes by configured code lists so the mapping layer sees one shape for both.

A reader never blocks: ``poll()`` drains what is readable, keeps a partial record for the next
call, and reports a lost device (EOF, ENODEV, EIO) as ``connected = False`` instead of raising.
Malformed input is counted, never silently skipped.
"""
from __future__ import annotations

import errno
import os
import struct
from dataclasses import dataclass, field

JS_EVENT = struct.Struct("<IhBB")
JS_EVENT_BUTTON, JS_EVENT_AXIS, JS_EVENT_INIT = 0x01, 0x02, 0x80
JS_AXIS_MAX = 32767.0

INPUT_EVENT = struct.Struct("<qqHHi")
EV_SYN, EV_KEY, EV_ABS = 0x00, 0x01, 0x03

# Common gamepad evdev codes (Xbox/PS layouts as the Linux kernel reports them).
BTN_SOUTH, BTN_EAST, BTN_NORTH, BTN_WEST = 0x130, 0x131, 0x133, 0x134
BTN_TL, BTN_TR, BTN_SELECT, BTN_START, BTN_MODE = 0x136, 0x137, 0x13A, 0x13B, 0x13C
ABS_X, ABS_Y, ABS_Z, ABS_RX, ABS_RY, ABS_RZ = 0x00, 0x01, 0x02, 0x03, 0x04, 0x05
ABS_HAT0X, ABS_HAT0Y = 0x10, 0x11


@dataclass
class JoystickState:
    axes: list[float]  # normalised to [-1, 1]
    buttons: list[bool]
    connected: bool = True
    events: int = 0
    last_event_time_s: float | None = None  # caller's clock, at the poll that saw the event
    counters: dict[str, int] = field(default_factory=lambda: {
        "unknown_axis": 0, "unknown_button": 0, "unknown_event_type": 0, "read_errors": 0})


class _Reader:
    record: struct.Struct

    def __init__(self, fd: int, num_axes: int, num_buttons: int):
        self.fd = fd
        os.set_blocking(fd, False)
        self.state = JoystickState(axes=[0.0] * num_axes, buttons=[False] * num_buttons)
        self._pending = b""

    def poll(self, now_s: float) -> JoystickState:
        """Drain readable bytes and update the state; never blocks, never raises on I/O loss."""
        if not self.state.connected:
            return self.state
        chunks = []
        while True:
            try:
                chunk = os.read(self.fd, 4096)
            except BlockingIOError:
                break
            except OSError as error:
                self.state.counters["read_errors"] += 1
                if error.errno in (errno.ENODEV, errno.EIO, errno.EBADF):
                    self.state.connected = False
                break
            if not chunk:  # EOF: the writer (device, pipe) is gone
                self.state.connected = False
                break
            chunks.append(chunk)
        data = self._pending + b"".join(chunks)
        size = self.record.size
        usable = len(data) - len(data) % size
        for offset in range(0, usable, size):
            if self._handle(self.record.unpack_from(data, offset)):
                self.state.events += 1
                self.state.last_event_time_s = now_s
        self._pending = data[usable:]
        return self.state

    def _handle(self, fields) -> bool:
        raise NotImplementedError


class JsReader(_Reader):
    """Linux joystick API (``/dev/input/jsN``)."""

    record = JS_EVENT

    def _handle(self, fields) -> bool:
        _time_ms, value, kind, number = fields
        kind &= ~JS_EVENT_INIT
        if kind == JS_EVENT_AXIS:
            if number >= len(self.state.axes):
                self.state.counters["unknown_axis"] += 1
                return False
            self.state.axes[number] = max(-1.0, value / JS_AXIS_MAX)
            return True
        if kind == JS_EVENT_BUTTON:
            if number >= len(self.state.buttons):
                self.state.counters["unknown_button"] += 1
                return False
            self.state.buttons[number] = bool(value)
            return True
        self.state.counters["unknown_event_type"] += 1
        return False


@dataclass(frozen=True)
class AbsAxis:
    code: int
    minimum: int
    maximum: int


class EvdevReader(_Reader):
    """evdev (``/dev/input/eventN``): axes and buttons by configured codes."""

    record = INPUT_EVENT

    def __init__(self, fd: int, axes: list[AbsAxis], button_codes: list[int]):
        super().__init__(fd, len(axes), len(button_codes))
        self._axis_index = {a.code: i for i, a in enumerate(axes)}
        self._axes = axes
        self._button_index = {code: i for i, code in enumerate(button_codes)}

    def _handle(self, fields) -> bool:
        _sec, _usec, kind, code, value = fields
        if kind == EV_SYN:
            return False
        if kind == EV_ABS:
            index = self._axis_index.get(code)
            if index is None:
                self.state.counters["unknown_axis"] += 1
                return False
            axis = self._axes[index]
            span = axis.maximum - axis.minimum
            normalised = 2.0 * (value - axis.minimum) / span - 1.0
            self.state.axes[index] = min(1.0, max(-1.0, normalised))
            return True
        if kind == EV_KEY:
            index = self._button_index.get(code)
            if index is None:
                self.state.counters["unknown_button"] += 1
                return False
            self.state.buttons[index] = value != 0  # 1 press, 2 autorepeat, 0 release
            return True
        self.state.counters["unknown_event_type"] += 1
        return False


def js_event_bytes(kind: int, number: int, value: int, time_ms: int = 0) -> bytes:
    """Encode one js_event (for tests and the replay tool)."""
    return JS_EVENT.pack(time_ms & 0xFFFFFFFF, value, kind, number)


def input_event_bytes(kind: int, code: int, value: int, time_s: float = 0.0) -> bytes:
    sec = int(time_s)
    return INPUT_EVENT.pack(sec, int((time_s - sec) * 1e6), kind, code, value)
