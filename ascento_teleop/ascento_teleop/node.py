"""ROS 2 wrapper of the teleop core: reads the joystick, publishes goal_pose / stair_mode / estop.

Joystick loss (device gone, or never found) stops the goal_pose heartbeat, which the policy node
treats as teleop loss (hold position, then a controlled stop); the node logs it, counts it, and
retries opening the device every ``reconnect_period_s``.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from ascento_core.callback_guard import GuardedCallbacks, init_ros
from ascento_core.config import ConfigError, load_config_file
from ascento_core.paths import config_file
from ascento_core.qos import rclpy_profile
from ascento_core.robot import load_robot
from ascento_teleop.joystick import AbsAxis, EvdevReader, JsReader
from ascento_teleop.mapping import TeleopConfig, TeleopMapper

# docs/interfaces.md "QoS profiles", from their one definition (ascento_core.qos)
COMMAND_QOS = rclpy_profile("command")
LATCHED_QOS = rclpy_profile("latched")


def open_reader(config: TeleopConfig, fd: int):
    if config.device_format == "js":
        return JsReader(fd, config.num_axes, config.num_buttons)
    axes = [AbsAxis(code, lo, hi) for code, lo, hi in
            zip(config.evdev_axis_codes, config.evdev_axis_min, config.evdev_axis_max)]
    return EvdevReader(fd, axes[:config.num_axes], config.evdev_button_codes[:config.num_buttons])


class TeleopNode(GuardedCallbacks, Node):
    def __init__(self, config: TeleopConfig, **node_options):
        super().__init__("ascento_teleop", **node_options)
        self.config = config
        robot = load_robot()
        self.mapper = TeleopMapper(config, robot.height_command_range_m, robot.default_base_height_m)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", COMMAND_QOS)
        self.stair_pub = self.create_publisher(Bool, "stair_mode", LATCHED_QOS)
        self.estop_pub = self.create_publisher(Bool, "estop", LATCHED_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.policy_services = {name: self.create_client(Trigger, f"policy/{name}")
                        for name in ("start", "stop", "reset_estop")}
        self.reader = None
        self.fd = None
        self.disconnects = 0
        self.open_failures = 0
        self.service_unavailable = 0
        self._next_open_s = 0.0
        self._stair_published = None
        self.estop_pub.publish(Bool(data=False))
        self._publish_stair(self.mapper.stair_mode)
        self.create_timer(1.0 / config.publish_rate_hz, self._tick)
        self.create_timer(1.0, self._diagnostics)
        self._try_open()

    def _try_open(self) -> None:
        self._next_open_s = time.monotonic() + self.config.reconnect_period_s
        try:
            self.fd = os.open(self.config.device_path, os.O_RDONLY | os.O_NONBLOCK)
        except OSError as error:
            self.open_failures += 1
            self.get_logger().error(
                f"joystick not available at {self.config.device_path} ({error.strerror}); "
                "check the device path (device_path), the 'input' group permissions, the cable; "
                f"retrying every {self.config.reconnect_period_s} s",
                throttle_duration_sec=10.0)
            return
        self.reader = open_reader(self.config, self.fd)
        self.get_logger().info(f"joystick open: {self.config.device_path} ({self.config.device_format})")

    def _close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
        self.fd, self.reader = None, None

    def _publish_stair(self, value: bool) -> None:
        if value != self._stair_published:
            self.stair_pub.publish(Bool(data=value))
            self._stair_published = value
            self.get_logger().info(f"stair mode {'ON' if value else 'OFF'}")

    def _call(self, name: str) -> None:
        client = self.policy_services[name]
        if not client.service_is_ready():
            self.service_unavailable += 1
            self.get_logger().warning(f"policy/{name} is not available; is the policy node running?")
            return
        client.call_async(Trigger.Request())

    def _tick(self) -> None:
        if self.reader is None:
            if time.monotonic() >= self._next_open_s:
                self._try_open()
            return
        state = self.reader.poll(time.monotonic())
        if not state.connected:
            self.disconnects += 1
            self.get_logger().error("joystick lost: goal_pose heartbeat stops (the policy holds "
                                    "position, then stops); reconnecting")
            self._close()
            return
        command = self.mapper.update(state.axes, state.buttons)
        if command.estop_pressed:
            self.estop_pub.publish(Bool(data=True))
            self.get_logger().warning("E-STOP pressed")
        if command.start_pressed:
            self.estop_pub.publish(Bool(data=False))
            self._call("reset_estop")
            self._call("start")
        if command.stop_pressed:
            self._call("stop")
        if command.height_clamped:
            self.get_logger().warning(f"height command held at the robot's limit "
                                      f"{self.mapper.height_m:.2f} m")
        self._publish_stair(command.stair_mode)
        msg = PoseStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = "base_yaw"
        msg.pose.position.x = command.goal_x_m
        msg.pose.position.y = command.goal_y_m
        msg.pose.position.z = command.height_m
        msg.pose.orientation.w = math.cos(command.heading_error_rad / 2.0)
        msg.pose.orientation.z = math.sin(command.heading_error_rad / 2.0)
        self.goal_pub.publish(msg)

    def _diagnostics(self) -> None:
        state = self.reader.state if self.reader else None
        status = DiagnosticStatus(name="ascento_teleop: joystick", hardware_id=self.config.device_path)
        status.level = DiagnosticStatus.OK if state else DiagnosticStatus.ERROR
        status.message = "connected" if state else "no joystick"
        values = {"disconnects": self.disconnects, "open_failures": self.open_failures,
                  "service_unavailable": self.service_unavailable,
                  "height_clamped": self.mapper.height_clamp_count,
                  "stair_mode": self.mapper.stair_mode, "height_m": round(self.mapper.height_m, 3)}
        if state:
            values.update(events=state.events, **state.counters)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)


def load_teleop_config(path: str | None, overrides: dict | None = None) -> TeleopConfig:
    source = path or config_file("ascento_teleop", "teleop.yaml")
    return load_config_file(TeleopConfig, source, section="teleop", overrides=overrides)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ascento teleop")
    add_arguments(parser)
    args, ros_args = parser.parse_known_args(argv)
    return run(args, ros_args)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", help="teleop YAML (default: the package's config/teleop.yaml)")
    parser.add_argument("--device", help="override device_path")
    parser.add_argument("--format", choices=("js", "evdev"), help="override device_format")


def run(args, ros_args=None) -> int:
    overrides = {}
    if args.device:
        overrides["device_path"] = args.device
    if args.format:
        overrides["device_format"] = args.format
    try:
        config = load_teleop_config(args.config, overrides)
    except ConfigError as error:
        print(f"ascento teleop: bad configuration: {error}", file=sys.stderr)
        return 2
    init_ros(args=ros_args)
    node = TeleopNode(config)
    try:
        while rclpy.ok(context=node.context) and not node.callback_guard.stop_requested:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node._close()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "teleop", help="joystick teleop node (goal_pose, stair_mode, estop)",
        description="Reads a Linux joystick (js or evdev format) and publishes the policy's "
        "teleop topics. Stick at rest = hold position; hold the deadman to move.")
    add_arguments(parser)
    parser.set_defaults(func=lambda args: run(args, []))


if __name__ == "__main__":
    sys.exit(main())
