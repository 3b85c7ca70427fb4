"""A lockstep test driver for the policy node over DDS: publishes IMU + joint samples stamped at
each period start and waits for the command stamped with it (as the lockstep sim does)."""
from __future__ import annotations

import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, Float32MultiArray, String
from std_srvs.srv import Trigger

from ascento_core.robot import load_robot
from ascento_policy.node import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS, build_node
from ascento_policy.settings import load_settings

PERIOD_NS = 20_000_000


class LockstepHarness:
    def __init__(self, actor_path, namespace: str, overrides: dict | None = None):
        from rclpy.executors import SingleThreadedExecutor

        self.robot = load_robot()
        settings = load_settings(overrides=overrides or {})
        self.node = build_node(settings, model_path=actor_path, namespace=namespace,
                               parameter_overrides=[Parameter("use_sim_time", value=True)])
        d = self.driver = rclpy.create_node("policy_test_driver", namespace=namespace)
        self.imu_pub = d.create_publisher(Imu, "imu", SENSOR_QOS)
        self.joint_pub = d.create_publisher(JointState, "joint_states", SENSOR_QOS)
        self.goal_pub = d.create_publisher(PoseStamped, "goal_pose", COMMAND_QOS)
        self.estop_pub = d.create_publisher(Bool, "estop", LATCHED_QOS)
        self.commands, self.shadow, self.observations, self.actions = [], [], [], []
        self.states, self.fingerprints = [], []
        d.create_subscription(JointState, "joint_commands", self.commands.append, COMMAND_QOS)
        d.create_subscription(JointState, "policy/shadow_joint_commands", self.shadow.append,
                              COMMAND_QOS)
        d.create_subscription(Float32MultiArray, "policy/observation", self.observations.append,
                              SENSOR_QOS)
        d.create_subscription(Float32MultiArray, "policy/action", self.actions.append, SENSOR_QOS)
        d.create_subscription(String, "policy/state", lambda m: self.states.append(m.data),
                              LATCHED_QOS)
        d.create_subscription(String, "policy/contract_fingerprint",
                              lambda m: self.fingerprints.append(m.data), LATCHED_QOS)
        self.diagnostics = []
        d.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 10)
        self.clients = {name: d.create_client(Trigger, f"policy/{name}")
                        for name in ("start", "stop", "reset_estop")}
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.executor.add_node(d)
        self.spin_until(lambda: self.node.count_publishers("joint_states") > 0
                        and self.driver.count_subscribers("joint_commands") > 0
                        and self.joint_pub.get_subscription_count() > 0
                        and self.imu_pub.get_subscription_count() > 0
                        and self.node.observation_pub.get_subscription_count() > 0
                        and self.node.action_pub.get_subscription_count() > 0
                        and self.node.shadow_pub.get_subscription_count() > 0
                        and self.node.command_pub.get_subscription_count() > 0
                        and all(c.service_is_ready() for c in self.clients.values())
                        and self.fingerprints and self.states, what="discovery")

    def spin_until(self, condition, timeout_s: float = 5.0, what: str = "condition"):
        end = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > end:
                raise AssertionError(f"timed out waiting for {what}")
            self.executor.spin_once(timeout_sec=0.02)

    def spin_for(self, seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def publish(self, k: int, *, position=None, gyro=(0.0, 0.0, 0.0),
                orientation=(1.0, 0.0, 0.0, 0.0), names=None, imu=True, joints=True):
        stamp_ns = k * PERIOD_NS
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        if imu:
            msg = Imu()
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
            msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z = \
                (float(v) for v in orientation)
            msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = \
                (float(v) for v in gyro)
            msg.linear_acceleration.z = 9.81
            self.imu_pub.publish(msg)
        if joints:
            msg = JointState()
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
            msg.name = list(names or self.robot.joint_names)
            msg.position = [float(v) for v in (self.robot.default_position_rad
                                               if position is None else position)]
            msg.velocity = [0.0] * 6
            self.joint_pub.publish(msg)
        return stamp_ns

    def step(self, k: int, topic: str = "commands", **kwargs):
        """Publish period k's samples and return the message answering it (stamped k)."""
        stamp_ns = self.publish(k, **kwargs)
        received = getattr(self, topic)

        def answered():
            return any(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec == stamp_ns
                       for m in received[-3:])

        self.spin_until(answered, what=f"{topic} stamped {stamp_ns} ns")
        return received[-1]

    def wait_state(self, prefix: str) -> str:
        """The latest policy/state message once one starts with ``prefix``."""
        self.spin_until(lambda: any(s.startswith(prefix) for s in self.states),
                        what=f"policy/state '{prefix}...' (got {self.states})")
        return [s for s in self.states if s.startswith(prefix)][-1]

    def call(self, name: str):
        future = self.clients[name].call_async(Trigger.Request())
        self.spin_until(future.done, what=f"policy/{name}")
        return future.result()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.driver.destroy_node()


def positions(msg) -> np.ndarray:
    return np.array(msg.position)
