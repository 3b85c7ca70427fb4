"""Recorder node: every interface topic, raw CDR, into a rosbag2 MCAP folder.

Timestamps are the node clock at reception (sim time when ``use_sim_time`` is set, as in
lockstep), so a recording of a lockstep run lines up with the sim's periods. The bag's metadata
holds the git commit, the policy contract fingerprint heard on ``policy/contract_fingerprint``
and the terrain description heard on ``sim_ground_truth/terrain``.
"""
from __future__ import annotations

import argparse
import datetime
import importlib
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ascento_core.callback_guard import init_ros, stop_signal_received
from ascento_core.config import ConfigError, field, load_config_file, positive
from ascento_core.paths import config_file
from ascento_record.bag import BagWriter


@dataclass
class RecordConfig:
    topics: dict[str, str] = field({}, "topic -> message type (package/msg/Type)")
    latched_topics: list[str] = field([], "topics published TRANSIENT_LOCAL (modes, fingerprints)")
    sensor_topics: list[str] = field([], "topics published with the BEST_EFFORT sensor profile "
                                     "(a RELIABLE subscription would not match them)")
    queue_depth: int = field(50, "subscription queue depth", check=positive)

    def validate(self) -> str | None:
        if not self.topics:
            return "topics: at least one topic to record"
        for topic, msgtype in self.topics.items():
            parts = msgtype.split("/")
            if len(parts) != 3 or parts[1] != "msg":
                return f"topics.{topic}: type '{msgtype}' must look like sensor_msgs/msg/Imu"
        for key in ("latched_topics", "sensor_topics"):
            for topic in getattr(self, key):
                if topic not in self.topics:
                    return f"{key}: '{topic}' is not in topics"
        both = set(self.latched_topics) & set(self.sensor_topics)
        if both:
            return f"sensor_topics: {sorted(both)} are also in latched_topics"
        return None


def load_record_config(path: str | None) -> RecordConfig:
    return load_config_file(RecordConfig, path or config_file("ascento_record", "record.yaml"),
                            section="record")


def message_class(msgtype: str):
    package, _, name = msgtype.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError):
        raise ConfigError(f"topics: message type '{msgtype}' is not installed") from None


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent,
                             capture_output=True, text=True, timeout=5)
        return out.stdout.strip() if out.returncode == 0 else "unknown"
    except OSError:
        return "unknown"


def make_recorder(node, config: RecordConfig, bag_path: Path, extra_metadata: dict | None = None):
    """Subscribe ``node`` to every topic of ``config``, writing into a new bag; returns the writer."""
    from ascento_core.qos import rclpy_profile
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    resolved = {node.resolve_topic_name(t): (t, m) for t, m in config.topics.items()}
    writer = BagWriter(bag_path, {name: msgtype for name, (_, msgtype) in resolved.items()}, {
        "git_commit": git_commit(), "host": socket.gethostname(), "namespace": node.get_namespace(),
        "started_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(),
        **(extra_metadata or {})})
    clock = node.get_clock()

    def callback(name: str, relative: str):
        def on_message(raw: bytes) -> None:
            writer.write(name, clock.now().nanoseconds, raw)
            if relative == "policy/contract_fingerprint":
                writer.metadata["contract_fingerprint"] = deserialize_message(raw, String).data
            elif relative == "sim_ground_truth/terrain":
                writer.metadata["terrain"] = deserialize_message(raw, String).data
        return on_message

    for name, (relative, msgtype) in resolved.items():
        if relative in config.latched_topics:
            qos = rclpy_profile("latched")
        elif relative in config.sensor_topics:
            qos = rclpy_profile("sensor", depth=config.queue_depth)
        else:
            qos = rclpy_profile("command", depth=config.queue_depth)
        node.create_subscription(message_class(msgtype), relative, callback(name, relative), qos, raw=True)
    return writer


def run(args) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.parameter import Parameter

    try:
        config = load_record_config(args.config)
        for msgtype in config.topics.values():
            message_class(msgtype)
    except ConfigError as error:
        print(f"ascento record: bad configuration: {error}", file=sys.stderr)
        return 2
    bag_path = Path(args.output or f"runs/bags/ascento_{time.strftime('%Y%m%d_%H%M%S')}")
    bag_path.parent.mkdir(parents=True, exist_ok=True)
    init_ros()
    node = rclpy.create_node("ascento_recorder", namespace=args.namespace or "")
    if args.use_sim_time:
        node.set_parameters([Parameter("use_sim_time", value=True)])
    writer = make_recorder(node, config, bag_path)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    node.get_logger().info(f"recording {len(config.topics)} topics into {bag_path}")
    deadline = time.monotonic() + args.duration if args.duration else None
    try:
        while (rclpy.ok() and not stop_signal_received()
               and (deadline is None or time.monotonic() < deadline)):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        writer.close()
        print(f"ascento record: {bag_path}: {sum(writer.counts.values())} messages "
              f"({', '.join(f'{t}={n}' for t, n in writer.counts.items() if n)})", flush=True)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--output", "-o", help="new bag folder (default runs/bags/ascento_<time>)")
    parser.add_argument("--config", help="recorder YAML (default: the package's config/record.yaml)")
    parser.add_argument("--namespace", help="robot namespace (e.g. /ascento)")
    parser.add_argument("--duration", type=float, help="stop after this many seconds (wall)")
    parser.add_argument("--use-sim-time", action="store_true", help="stamp with /clock (lockstep)")


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "record", help="record the stack's topics to rosbag2 (MCAP)",
        description="Records every topic of docs/interfaces.md (config/record.yaml) as raw CDR into "
        "a rosbag2 MCAP folder, with the git commit and the policy contract fingerprint in its "
        "metadata. Ctrl-C (or --duration) stops and closes the bag.")
    add_arguments(parser)
    parser.set_defaults(func=run)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="recorder_node")
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
