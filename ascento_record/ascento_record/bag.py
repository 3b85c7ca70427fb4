"""rosbag2 (MCAP) files without rosbag2: writing and reading serialized CDR messages.

Messages stay in the CDR bytes DDS delivered (rclpy raw subscriptions), so recording costs no
(de)serialization; ``rosbags`` writes the MCAP container with the Jazzy message definitions, so
``ros2 bag info/play`` on a robot with rosbag2 reads the files as well. Each bag carries custom
metadata: the policy contract fingerprint, the git commit, and what the recorder knew of the run.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import yaml
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
METADATA_KEY = "ascento"


class BagError(ValueError):
    pass


def ros_type_name(msg_type) -> str:
    """'sensor_msgs/msg/Imu' for the rclpy class sensor_msgs.msg.Imu."""
    module = msg_type.__module__.split(".")
    return f"{module[0]}/{module[1]}/{msg_type.__name__}"


class BagWriter:
    def __init__(self, path: Path, topics: dict[str, str], metadata: dict):
        path = Path(path)
        if path.exists():
            raise BagError(f"{path} exists; rosbag2 writes a new folder")
        unknown = sorted(t for t in topics.values() if t not in TYPESTORE.types)
        if unknown:
            raise BagError(f"message types not in the Jazzy type store: {unknown}")
        self.path = path
        self._writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self.metadata = dict(metadata)
        self._connections = {topic: self._writer.add_connection(topic, msgtype, typestore=TYPESTORE)
                             for topic, msgtype in topics.items()}
        self.counts = {topic: 0 for topic in topics}

    def write(self, topic: str, stamp_ns: int, raw: bytes) -> None:
        self._writer.write(self._connections[topic], stamp_ns, raw)
        self.counts[topic] += 1

    def close(self) -> None:
        """Write the metadata (as known at the end: e.g. a fingerprint heard during the run)."""
        self._writer.set_custom_data(METADATA_KEY, json.dumps(
            {**self.metadata, "message_counts": self.counts}, sort_keys=True))
        self._writer.close()


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    stamp_ns: int
    raw: bytes


def read_metadata(path: Path) -> dict:
    """The ascento entry of the bag's custom_data (rosbag2 metadata.yaml, version >= 6)."""
    info_file = Path(path) / "metadata.yaml"
    if not info_file.is_file():
        raise BagError(f"{path} is not a rosbag2 folder (no metadata.yaml)")
    info = yaml.safe_load(info_file.read_text())["rosbag2_bagfile_information"]
    return json.loads((info.get("custom_data") or {}).get(METADATA_KEY, "{}"))


def read_bag(path: Path, topics: list[str] | None = None) -> Iterator[BagMessage]:
    """Messages in recording order (by receive time on the recorder's clock)."""
    path = Path(path)
    if not path.is_dir():
        raise BagError(f"{path} is not a rosbag2 folder")
    with Reader(path) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for connection, stamp_ns, raw in reader.messages(connections=connections):
            yield BagMessage(connection.topic, connection.msgtype, stamp_ns, bytes(raw))


def bag_summary(path: Path) -> dict:
    with Reader(Path(path)) as reader:
        return {
            "path": str(path),
            "duration_s": reader.duration / 1e9,
            "messages": reader.message_count,
            "topics": {c.topic: {"type": c.msgtype, "count": c.msgcount} for c in reader.connections},
            "metadata": read_metadata(path),
        }
