"""Pre-serialized CDR for the hot sensor messages (``sensor_msgs/Imu``, ``sensor_msgs/JointState``).

At 250 Hz per topic, turning a Python message into CDR costs the sim 5-6 us per write and the
reader 11-18 us per take (deserialization into Python objects), on the lockstep round trip. The
layout of these messages is fixed once the frame id, joint names and array lengths are: a
template is serialized once and each publish only patches the stamp and the float64 fields in
place (``rclpy`` publishes ``bytes`` as-is). Readers can look at a raw sample's stamp
(``stamp_ns_of_raw``) before deciding to deserialize it.

The layout rules (XCDR1 little endian, as Fast DDS writes ROS 2 messages): a 4-byte
encapsulation header, then each field aligned to its own size relative to the end of that header;
strings as uint32 length (including the terminating NUL) + bytes + NUL; sequences as uint32 count
+ elements. Nothing here imports rclpy; the templates are checked byte for byte against
``rclpy.serialization.serialize_message`` (all but the alignment padding, which Fast CDR leaves
uninitialized) by the tests and by the node that uses them, at startup.
"""
from __future__ import annotations

import struct
from typing import Sequence

import numpy as np

CDR_LE_HEADER = b"\x00\x01\x00\x00"
_STAMP = struct.Struct("<iI")


class CdrLayoutError(ValueError):
    pass


class CdrWriter:
    """Builds one message's bytes field by field and remembers where named float64 fields lie."""

    def __init__(self):
        self.buffer = bytearray(CDR_LE_HEADER)
        self.float64_fields: dict[str, tuple[int, int]] = {}  # name -> (byte offset, count)
        self.padding: list[int] = []  # offsets of alignment bytes (other writers leave garbage)

    def _align(self, size: int) -> None:
        pad = (-(len(self.buffer) - len(CDR_LE_HEADER))) % size
        self.padding.extend(range(len(self.buffer), len(self.buffer) + pad))
        self.buffer += b"\0" * pad

    def int32(self, value: int) -> None:
        self._align(4)
        self.buffer += struct.pack("<i", value)

    def uint32(self, value: int) -> None:
        self._align(4)
        self.buffer += struct.pack("<I", value)

    def string(self, text: str) -> None:
        data = text.encode("utf-8")
        self.uint32(len(data) + 1)
        self.buffer += data + b"\0"

    def header(self, frame_id: str) -> None:
        """std_msgs/Header: stamp (int32 sec, uint32 nanosec) then frame_id."""
        self.int32(0)
        self.uint32(0)
        self.string(frame_id)

    def float64s(self, name: str | None, values: Sequence[float]) -> None:
        """A fixed-size float64 array (or a run of float64 fields, e.g. a Vector3)."""
        values = np.asarray(values, dtype="<f8").ravel()
        self._align(8)  # also before an empty sequence's (absent) elements: Fast CDR does
        if name is not None:
            self.float64_fields[name] = (len(self.buffer), int(values.size))
        self.buffer += values.tobytes()

    def float64_sequence(self, name: str | None, values: Sequence[float]) -> None:
        values = np.asarray(values, dtype="<f8").ravel()
        self.uint32(int(values.size))
        self.float64s(name, values)

    def string_sequence(self, texts: Sequence[str]) -> None:
        self.uint32(len(texts))
        for text in texts:
            self.string(text)


class CdrTemplate:
    """A serialized message whose stamp and named float64 fields are rewritten in place."""

    def __init__(self, writer: CdrWriter):
        self._buffer = bytearray(writer.buffer)
        self._views = {name: np.frombuffer(self._buffer, dtype="<f8", count=count, offset=offset)
                       for name, (offset, count) in writer.float64_fields.items()}
        self.field_names = tuple(self._views)
        self._meaningful = np.ones(len(self._buffer), dtype=bool)
        self._meaningful[writer.padding] = False

    def same_message_as(self, serialized: bytes) -> bool:
        """Whether ``serialized`` holds the same message as this template now: equal length and
        equal bytes except alignment padding (Fast CDR does not clear it: rclpy's bytes carry
        whatever its buffer held there)."""
        if len(serialized) != len(self._buffer):
            return False
        ours = np.frombuffer(self._buffer, dtype=np.uint8)
        theirs = np.frombuffer(serialized, dtype=np.uint8)
        return bool(np.array_equal(ours[self._meaningful], theirs[self._meaningful]))

    def set_stamp_ns(self, stamp_ns: int) -> None:
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        _STAMP.pack_into(self._buffer, len(CDR_LE_HEADER), sec, nanosec)

    def set(self, name: str, values) -> None:
        view = self._views[name]
        values = np.asarray(values, dtype=np.float64)
        if values.shape != view.shape:
            raise CdrLayoutError(f"field '{name}' holds {view.size} float64, got shape "
                                 f"{values.shape}")
        view[:] = values

    def to_bytes(self) -> bytes:
        return bytes(self._buffer)


def imu_template(frame_id: str, orientation_covariance, angular_velocity_covariance,
                 linear_acceleration_covariance) -> CdrTemplate:
    """sensor_msgs/Imu. Fields: ``orientation_xyzw`` (geometry_msgs/Quaternion is x, y, z, w),
    ``angular_velocity``, ``linear_acceleration``; the covariances are fixed at construction."""
    w = CdrWriter()
    w.header(frame_id)
    w.float64s("orientation_xyzw", [0.0, 0.0, 0.0, 1.0])
    w.float64s(None, _nine(orientation_covariance, "orientation_covariance"))
    w.float64s("angular_velocity", [0.0] * 3)
    w.float64s(None, _nine(angular_velocity_covariance, "angular_velocity_covariance"))
    w.float64s("linear_acceleration", [0.0] * 3)
    w.float64s(None, _nine(linear_acceleration_covariance, "linear_acceleration_covariance"))
    return CdrTemplate(w)


def joint_state_template(names: Sequence[str], *, position: bool = True, velocity: bool = True,
                         effort: bool = True, frame_id: str = "") -> CdrTemplate:
    """sensor_msgs/JointState with these names; each enabled array has one value per name,
    a disabled one is empty."""
    w = CdrWriter()
    w.header(frame_id)
    w.string_sequence(list(names))
    n = len(names)
    for field, enabled in (("position", position), ("velocity", velocity), ("effort", effort)):
        w.float64_sequence(field if enabled else None, [0.0] * (n if enabled else 0))
    return CdrTemplate(w)


def _nine(values, what: str) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64).ravel()
    if array.size != 9:
        raise CdrLayoutError(f"{what} needs 9 values, got {array.size}")
    return array


def between_periods(raw: bytes, period_ns: int) -> bool:
    """Whether a serialized sample's stamp lies strictly between two control-period starts
    (multiples of ``period_ns``); False when the stamp cannot be read from the bytes."""
    stamp_ns = stamp_ns_of_raw(raw)
    return stamp_ns is not None and stamp_ns % period_ns != 0


def stamp_ns_of_raw(raw: bytes) -> int | None:
    """The header stamp (ns) of a serialized message that starts with a std_msgs/Header, or
    None when it is not little-endian CDR (then deserialize it)."""
    if len(raw) < 12 or raw[:2] != CDR_LE_HEADER[:2]:
        return None
    sec, nanosec = _STAMP.unpack_from(raw, len(CDR_LE_HEADER))
    return sec * 1_000_000_000 + nanosec
