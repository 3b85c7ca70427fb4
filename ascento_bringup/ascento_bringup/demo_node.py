"""The demo's operator side: a scripted teleop node and a monitor node, one process, sim time.

``python -m ascento_bringup.demo_node [--config FILE] [--set demo.KEY=VALUE ...]``

- ``ascento_demo_teleop`` publishes ``goal_pose`` heartbeats (20 Hz of sim time, sent on the
  ground-truth ticks, whose stamps are the sim clock) and ``stair_mode`` (latched, on change),
  from ``demo_core.GoalScript`` and ``sim_ground_truth/odom``;
- ``ascento_demo_monitor`` prints the table (time, x, z, pitch, policy state, distance to goal)
  and the result line, then exits: 0 = reached the goal without falling.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Bool, String

from ascento_core.config import ConfigError
from ascento_core.robot import load_robot
from ascento_core.terrain import make_terrain
from ascento_policy.node import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS

from ascento_bringup.demo_core import (TABLE_HEADER, DemoMonitorCore, GoalScript,
                                       GroundTruthSample, TeleopCommand, format_row,
                                       format_verdict)
from ascento_bringup.settings import DemoConfig, load_bringup_config, parse_overrides
from ascento_bringup.stack import DEMO_READY_TEXT


def _stamp_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _sample_from(msg: Odometry) -> GroundTruthSample:
    """Sequence time = sim time: the lockstep sim starts at 0 with its first period, so the
    script runs the same whenever this process joined."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return GroundTruthSample(_stamp_s(msg.header.stamp), np.array([p.x, p.y, p.z]),
                             np.array([q.w, q.x, q.y, q.z]))


class ScriptedTeleopNode(Node):
    """What a person with the joystick would send, steering toward a fixed spot."""

    def __init__(self, config: DemoConfig, script: GoalScript):
        super().__init__("ascento_demo_teleop",
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.script = script
        self.period_s = 1.0 / config.heartbeat_rate_hz
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", COMMAND_QOS)
        self.stair_pub = self.create_publisher(Bool, "stair_mode", LATCHED_QOS)
        self.create_subscription(Odometry, "sim_ground_truth/odom", self.on_odom, SENSOR_QOS)
        self.next_heartbeat_s = 0.0
        self.stair_mode: bool | None = None
        self.heartbeats = 0
        self.heartbeats_from_odom = 0
        self.phase = None

    def on_odom(self, msg: Odometry) -> None:
        sample = _sample_from(msg)
        if sample.t_s + 1e-9 < self.next_heartbeat_s:
            return
        while self.next_heartbeat_s <= sample.t_s + 1e-9:
            self.next_heartbeat_s += self.period_s
        command = self.script.command(sample.t_s, sample.position_m, sample.orientation_wxyz)
        if command.phase != self.phase:
            self.get_logger().info(f"t={sample.t_s:.2f} s: phase {command.phase}: goal "
                                   f"({command.goal_xy_m[0]:.2f}, {command.goal_xy_m[1]:.2f}) m "
                                   f"relative, stair mode {'on' if command.stair_mode else 'off'}")
            self.phase = command.phase
        self.publish(command, msg.header.stamp)
        self.heartbeats_from_odom += 1

    def publish(self, command: TeleopCommand, stamp) -> None:
        if command.stair_mode != self.stair_mode:
            self.stair_pub.publish(Bool(data=command.stair_mode))
            self.stair_mode = command.stair_mode
        goal = PoseStamped()
        goal.header.stamp = stamp
        goal.header.frame_id = "base_yaw"
        goal.pose.position.x, goal.pose.position.y = command.goal_xy_m
        goal.pose.position.z = command.height_m
        half = 0.5 * command.heading_error_rad
        goal.pose.orientation.w, goal.pose.orientation.z = math.cos(half), math.sin(half)
        self.goal_pub.publish(goal)
        self.heartbeats += 1


class DemoMonitorNode(Node):
    def __init__(self, core: DemoMonitorCore):
        super().__init__("ascento_demo_monitor",
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.core = core
        self.first_sample_s: float | None = None
        self.create_subscription(Odometry, "sim_ground_truth/odom", self.on_odom, SENSOR_QOS)
        self.create_subscription(String, "policy/state", self.on_state, LATCHED_QOS)

    def on_state(self, msg: String) -> None:
        self.core.policy_state = msg.data.split(":", 1)[0].strip()
        print(f"policy state: {msg.data}", flush=True)

    def on_odom(self, msg: Odometry) -> None:
        sample = _sample_from(msg)
        if self.first_sample_s is None:
            self.first_sample_s = sample.t_s
            if sample.t_s > self.core.config.table_period_s:
                print(f"monitor joined late: first ground truth at t={sample.t_s:.2f} s",
                      flush=True)
            print(TABLE_HEADER, flush=True)
        row = self.core.observe(sample)
        if row is not None:
            print(format_row(row), flush=True)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ascento_bringup.demo_node",
                                     description="scripted teleop + monitor of the full demo")
    parser.add_argument("--config", default=None, help="bringup YAML")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a key of the bringup YAML")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        config = load_bringup_config(args.config, parse_overrides(args.overrides)).demo
    except ConfigError as error:
        print(f"demo operator: bad configuration: {error}", file=sys.stderr)
        return 2
    robot = load_robot()
    script = GoalScript(config, robot.default_base_height_m)
    terrain = make_terrain("step", seed=config.seed, **config.terrain_params())
    core = DemoMonitorCore(config, script, terrain)
    rclpy.init()
    from rclpy.experimental import EventsExecutor

    teleop = ScriptedTeleopNode(config, script)
    monitor = DemoMonitorNode(core)
    executor = EventsExecutor()
    executor.add_node(teleop)
    executor.add_node(monitor)
    start = time.monotonic()
    interrupted = False
    try:
        # Ready (the supervisor starts the sim on it) once the policy's endpoints are
        # discovered; until the first ground truth the heartbeat runs on wall time with "hold".
        ready = False
        next_wall_heartbeat = start
        while core.finished_because is None and teleop.heartbeats_from_odom == 0:
            now = time.monotonic()
            if not ready and teleop.goal_pub.get_subscription_count() > 0 \
                    and teleop.count_publishers("policy/state") > 0:
                ready = True
                print(f"{DEMO_READY_TEXT}: the policy's goal_pose and policy/state are matched",
                      flush=True)
            if now >= next_wall_heartbeat:
                teleop.publish(script.hold_command(), teleop.get_clock().now().to_msg())
                next_wall_heartbeat += teleop.period_s
            if now - start > config.start_wait_s:
                core.give_up(f"no {'ground truth' if ready else 'policy node'} within "
                             f"start_wait_s={config.start_wait_s} s")
            executor.spin_once(timeout_sec=0.01)
        while core.finished_because is None:
            elapsed = time.monotonic() - start
            if elapsed > config.wall_timeout_s:
                core.give_up(f"wall_timeout_s={config.wall_timeout_s} s passed")
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
    finally:
        heartbeats = teleop.heartbeats
        teleop.destroy_node()
        monitor.destroy_node()
        rclpy.try_shutdown()
    if interrupted:
        print("demo interrupted before the end of its sequence", flush=True)
        return 130
    verdict = core.verdict()
    print(f"{len(core.rows)} table rows, {heartbeats} goal_pose heartbeats sent", flush=True)
    print(format_verdict(verdict, config), flush=True)
    return 0 if verdict.success else 1


if __name__ == "__main__":
    sys.exit(main())
