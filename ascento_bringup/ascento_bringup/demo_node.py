"""The demo's operator side: a scripted teleop node and a monitor node, one process, sim time.

``python -m ascento_bringup.demo_node [--config FILE] [--set demo.KEY=VALUE ...]``

Start-up handshake (so that no DDS discovery delay eats into the sequence: the lockstep sim
runs several times faster than wall time as soon as the policy answers it): wait until the
ground truth, the policy's state, its ``goal_pose`` subscription and the ``sim/reset`` and
``policy/start`` services are all there; then ``sim/reset`` (the robot respawns upright in the
default pose; the pre-start periods in damping are discarded), wait for the new episode on
``sim_ground_truth/terrain``, ``policy/start``; the sequence's time 0 is the first ground truth
after the policy reports RUNNING.

- ``ascento_demo_teleop`` publishes ``goal_pose`` heartbeats (20 Hz of sim time, sent on the
  ground-truth ticks, whose stamps are the sim clock; "hold" on wall time before any ground
  truth) and ``stair_mode`` (latched, on change), from ``demo_core.GoalScript``;
- ``ascento_demo_monitor`` prints the table (time, x, z, pitch, policy state, distance to goal)
  and the result line, then exits: 0 = reached the goal without falling.
"""
from __future__ import annotations

import argparse
import json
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
from std_srvs.srv import Trigger

from ascento_core.callback_guard import GuardedCallbacks, init_ros
from ascento_core.config import ConfigError
from ascento_core.robot import load_robot
from ascento_core.terrain import make_terrain
from ascento_policy.node import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS

from ascento_bringup.demo_core import (TABLE_HEADER, DemoMonitorCore, GoalScript,
                                       GroundTruthSample, TeleopCommand, format_row,
                                       format_verdict)
from ascento_bringup.settings import DemoConfig, load_bringup_config, parse_overrides


class SequenceClock:
    """Sim time of the sequence's start, shared by the two nodes (None: not started)."""

    def __init__(self):
        self.start_s: float | None = None
        self.start_wall_s: float | None = None


def _stamp_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _sample_from(msg: Odometry, start_s: float) -> GroundTruthSample:
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return GroundTruthSample(_stamp_s(msg.header.stamp) - start_s, np.array([p.x, p.y, p.z]),
                             np.array([q.w, q.x, q.y, q.z]))


class ScriptedTeleopNode(GuardedCallbacks, Node):
    """What a person with the joystick would send, steering toward a fixed spot; before the
    sequence starts, "hold"."""

    def __init__(self, config: DemoConfig, script: GoalScript, clock: SequenceClock):
        super().__init__("ascento_demo_teleop",
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.script = script
        self.sequence = clock
        self.period_s = 1.0 / config.heartbeat_rate_hz
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", COMMAND_QOS)
        self.stair_pub = self.create_publisher(Bool, "stair_mode", LATCHED_QOS)
        self.create_subscription(Odometry, "sim_ground_truth/odom", self.on_odom, SENSOR_QOS)
        self.next_heartbeat_s = -math.inf
        self.stair_mode: bool | None = None
        self.heartbeats = 0
        self.odom_received = 0
        self.phase = None

    def on_odom(self, msg: Odometry) -> None:
        self.odom_received += 1
        stamp_s = _stamp_s(msg.header.stamp)
        if stamp_s + 1e-9 < self.next_heartbeat_s:
            return
        self.next_heartbeat_s = max(self.next_heartbeat_s + self.period_s, stamp_s)
        if self.sequence.start_s is None:
            self.publish(self.script.hold_command(), msg.header.stamp)
            return
        sample = _sample_from(msg, self.sequence.start_s)
        command = self.script.command(sample.t_s, sample.position_m, sample.orientation_wxyz)
        if command.phase != self.phase:
            self.get_logger().info(f"t={sample.t_s:.2f} s: phase {command.phase}: goal "
                                   f"({command.goal_xy_m[0]:.2f}, {command.goal_xy_m[1]:.2f}) m "
                                   f"relative, stair mode {'on' if command.stair_mode else 'off'}")
            self.phase = command.phase
        self.publish(command, msg.header.stamp)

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


class DemoMonitorNode(GuardedCallbacks, Node):
    """The table and the verdict; also drives the start-up handshake's inputs (state, episode)."""

    def __init__(self, core: DemoMonitorCore, clock: SequenceClock):
        super().__init__("ascento_demo_monitor",
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.core = core
        self.sequence = clock
        self.policy_state: str | None = None
        self.episode: int | None = None
        self.last_stamp_s: float | None = None
        self.create_subscription(Odometry, "sim_ground_truth/odom", self.on_odom, SENSOR_QOS)
        self.create_subscription(String, "policy/state", self.on_state, LATCHED_QOS)
        self.create_subscription(String, "sim_ground_truth/terrain", self.on_terrain, LATCHED_QOS)
        self.reset_client = self.create_client(Trigger, "sim/reset")
        self.start_client = self.create_client(Trigger, "policy/start")

    def on_state(self, msg: String) -> None:
        self.policy_state = msg.data.split(":", 1)[0].strip()
        self.core.policy_state = self.policy_state
        if self.sequence.start_s is not None and self.policy_state == "DAMPING" \
                and self.core.policy_stopped_because is None:
            self.core.policy_stopped_because = msg.data.split(":", 1)[-1].strip()
        print(f"policy state: {msg.data}", flush=True)

    def on_terrain(self, msg: String) -> None:
        self.episode = int(json.loads(msg.data).get("episode", 0))

    def on_odom(self, msg: Odometry) -> None:
        self.last_stamp_s = _stamp_s(msg.header.stamp)
        if self.sequence.start_s is None:
            if self.policy_state != "RUNNING" or self.core.finished_because is not None:
                return
            self.sequence.start_s = self.last_stamp_s
            self.sequence.start_wall_s = time.monotonic()
            print(f"sequence starts at sim time {self.sequence.start_s:.2f} s (t = 0 below)",
                  flush=True)
            print(TABLE_HEADER, flush=True)
        row = self.core.observe(_sample_from(msg, self.sequence.start_s))
        if row is not None:
            print(format_row(row), flush=True)


class StartUp:
    """The handshake, polled from the spin loop: graph -> sim/reset -> new episode ->
    policy/start -> RUNNING (then the monitor starts the sequence)."""

    def __init__(self, teleop: ScriptedTeleopNode, monitor: DemoMonitorNode):
        self.teleop, self.monitor = teleop, monitor
        self.step = "discover"
        self.future = None
        self.episode_before: int | None = None
        self.start_attempts = 0
        self.retry_at = 0.0

    def missing(self) -> list[str]:
        t, m = self.teleop, self.monitor
        checks = {"sim_ground_truth/odom": t.odom_received > 0 and m.last_stamp_s is not None,
                  "policy/state": m.policy_state is not None,
                  "sim_ground_truth/terrain": m.episode is not None,
                  "the policy's goal_pose subscription": t.goal_pub.get_subscription_count() > 0,
                  "sim/reset": m.reset_client.service_is_ready(),
                  "policy/start": m.start_client.service_is_ready()}
        return [name for name, ok in checks.items() if not ok]

    def poll(self) -> str | None:
        """Advance; returns an error text when the start failed for good."""
        m = self.monitor
        if self.step == "discover":
            if self.missing():
                return None
            print("demo operator: sim and policy discovered; sim/reset (respawn upright)",
                  flush=True)
            self.episode_before = m.episode
            self.future = m.reset_client.call_async(Trigger.Request())
            self.step = "reset"
        elif self.step == "reset" and self.future.done():
            if not self.future.result().success:
                return f"sim/reset refused: {self.future.result().message}"
            self.step = "new_episode"
        elif self.step == "new_episode" and m.episode is not None \
                and m.episode > self.episode_before:
            self.step = "start"
        elif self.step == "start" and time.monotonic() >= self.retry_at:
            self.start_attempts += 1
            self.future = m.start_client.call_async(Trigger.Request())
            self.step = "starting"
        elif self.step == "starting" and self.future.done():
            response = self.future.result()
            if response.success:
                print(f"demo operator: policy/start: {response.message}", flush=True)
                self.step = "started"
            elif self.start_attempts < 5:
                print(f"demo operator: policy/start refused ({response.message}); retrying",
                      flush=True)
                self.step, self.retry_at = "start", time.monotonic() + 0.2
            else:
                return f"policy/start refused {self.start_attempts} times: {response.message}"
        return None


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
    init_ros()
    from rclpy.experimental import EventsExecutor

    clock = SequenceClock()
    teleop = ScriptedTeleopNode(config, script, clock)
    monitor = DemoMonitorNode(core, clock)
    startup = StartUp(teleop, monitor)
    executor = EventsExecutor()
    executor.add_node(teleop)
    executor.add_node(monitor)
    start = time.monotonic()
    interrupted = False
    next_wall_heartbeat = start
    try:
        while core.finished_because is None:
            if teleop.callback_guard.stop_requested or monitor.callback_guard.stop_requested:
                raise KeyboardInterrupt  # a callback caught it (ascento_core.callback_guard)
            now = time.monotonic()
            if clock.start_s is None:
                if teleop.odom_received == 0 and now >= next_wall_heartbeat:
                    # No ground truth yet: the heartbeat runs on wall time.
                    teleop.publish(script.hold_command(), teleop.get_clock().now().to_msg())
                    next_wall_heartbeat += teleop.period_s
                failure = startup.poll()
                if failure is not None:
                    core.give_up(f"start failed: {failure}")
                elif now - start > config.start_wait_s:
                    missing = startup.missing()
                    core.give_up(f"not started within start_wait_s={config.start_wait_s} s "
                                 f"(step '{startup.step}'"
                                 f"{', missing: ' + ', '.join(missing) if missing else ''})")
            elif now - start > config.wall_timeout_s:
                core.give_up(f"wall_timeout_s={config.wall_timeout_s} s passed")
            executor.spin_once(timeout_sec=0.01 if clock.start_s is None else 0.1)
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
    print(f"{len(core.rows)} table rows, {heartbeats} goal_pose heartbeats sent, policy/start "
          f"after {startup.start_attempts} request(s)", flush=True)
    if clock.start_wall_s is not None and core.rows:
        wall_s = time.monotonic() - clock.start_wall_s
        sim_s = monitor.last_stamp_s - clock.start_s
        print(f"sequence: {sim_s:.1f} s of sim time in {wall_s:.1f} s wall "
              f"({sim_s / max(wall_s, 1e-9):.1f} x realtime, lockstep)", flush=True)
    print(format_verdict(verdict, config), flush=True)
    return 0 if verdict.success else 1


if __name__ == "__main__":
    sys.exit(main())
