"""A scripted controller behind the robot interface (imu + joint_states in, joint_commands out).

It answers once per control period with a command stamped with the stamp of the sample it was
computed from, which is what the lockstep sim waits for (docs/interfaces.md, Clock). Used by
``ascento demo``, ``ascento bench sim`` and the cross-process tests; the policy node is the real
client.
"""
from __future__ import annotations

import array
import time

import numpy as np
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState

from ascento_core.cdr import between_periods
from ascento_core.joint_command import JointCommand
from ascento_core.robot import RobotSpec
from ascento_sim_bridge.controllers import RobotReading
from ascento_sim_bridge.node import COMMAND_QOS, SENSOR_QOS, _doubles, stamp_msg, stamp_ns_of


class ControllerClient(Node):
    def __init__(self, robot: RobotSpec, controller, *, control_period_s: float = 0.02,
                 sensor_period_s: float = 0.004, node_name: str = "ascento_scripted_controller",
                 lockstep: bool = True, use_imu: bool = True, on_answer=None):
        super().__init__(node_name)
        self.robot = robot
        self.controller = controller
        self.period_ns = int(round(control_period_s * 1e9))
        self.tolerance_ns = int(round(sensor_period_s * 0.5e9))
        self.lockstep = lockstep  # lockstep: answer the samples on the period grid of sim time
        self.on_answer = on_answer  # called with (reading, command) after each answer
        self._index = {name: i for i, name in enumerate(robot.joint_names)}
        self._order_cache: dict[tuple, np.ndarray] = {}
        self._imu: tuple[int, np.ndarray, np.ndarray] | None = None
        self._joints: tuple[int, np.ndarray, np.ndarray] | None = None
        self._next_due_ns: int | None = None
        self.answered = 0
        self.first_answer: tuple[int, float] | None = None  # (stamp ns, monotonic s)
        self.last_answer: tuple[int, float] | None = None
        self.publisher = self.create_publisher(JointState, "joint_commands", COMMAND_QOS)
        self.use_imu = use_imu  # False: a controller of joint states alone (minimal client)
        # Raw subscriptions: a sample's stamp is read from its bytes, and only the samples that
        # are answered are deserialized (11-18 us each into Python objects).
        if use_imu:
            self.create_subscription(Imu, "imu", self._on_imu_raw, SENSOR_QOS, raw=True)
        else:
            self._imu = (None, np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))
        self.create_subscription(JointState, "joint_states", self._on_joints_raw, SENSOR_QOS,
                                 raw=True)
        self._msg = JointState()
        self._msg.name = list(robot.joint_names)

    def _wanted(self, raw: bytes) -> bool:
        # Lockstep answers only period starts: the samples in between (4 of 5 at 250 Hz sensors,
        # 50 Hz control) are dropped on their stamp before any conversion.
        return not (self.lockstep and between_periods(raw, self.period_ns))

    def _on_imu_raw(self, raw: bytes) -> None:
        if self._wanted(raw):
            self._on_imu(deserialize_message(raw, Imu))

    def _on_joints_raw(self, raw: bytes) -> None:
        if self._wanted(raw):
            self._on_joints(deserialize_message(raw, JointState))

    def _on_imu(self, msg: Imu) -> None:
        stamp_ns = stamp_ns_of(msg.header.stamp)
        o, w = msg.orientation, msg.angular_velocity
        self._imu = (stamp_ns, np.array([o.w, o.x, o.y, o.z]), np.array([w.x, w.y, w.z]))
        self._maybe_answer()

    def _on_joints(self, msg: JointState) -> None:
        stamp_ns = stamp_ns_of(msg.header.stamp)
        key = tuple(msg.name)
        order = self._order_cache.get(key)
        if order is None:
            order = self._order_cache[key] = np.array([key.index(n) for n in self.robot.joint_names])
        position = np.frombuffer(msg.position, dtype=np.float64)[order]
        velocity = np.frombuffer(msg.velocity, dtype=np.float64)[order]
        self._joints = (stamp_ns, position, velocity)
        self._maybe_answer()

    def _maybe_answer(self) -> None:
        if self._imu is None or self._joints is None:
            return
        if self.use_imu and self._imu[0] != self._joints[0]:
            return
        stamp = self._joints[0]
        if self.lockstep:
            if stamp % self.period_ns != 0 or stamp == self._next_due_ns:
                return
        elif self._next_due_ns is not None and stamp < self._next_due_ns:
            return
        reading = RobotReading(stamp_ns=stamp, orientation_wxyz=self._imu[1],
                               angular_velocity_rad_s=self._imu[2],
                               joint_position_rad=self._joints[1],
                               joint_velocity_rad_s=self._joints[2])
        command: JointCommand = self.controller(reading)
        self.publish_command(command, stamp)
        self._next_due_ns = stamp if self.lockstep else stamp + self.period_ns - self.tolerance_ns
        now = time.monotonic()
        self.answered += 1
        if self.first_answer is None:
            self.first_answer = (stamp, now)
        self.last_answer = (stamp, now)
        if self.on_answer is not None:
            self.on_answer(reading, command)

    def publish_command(self, command: JointCommand, stamp_ns: int) -> None:
        # The fields of to_message_fields (empty position = damping), from the arrays' bytes.
        msg = self._msg
        msg.header.stamp = stamp_msg(stamp_ns)
        msg.position = _doubles(command.position_rad) if command.position_rad is not None \
            else array.array("d")
        msg.velocity = _doubles(command.velocity_rad_s)
        msg.effort = _doubles(command.effort_nm)
        self.publisher.publish(msg)

    def realtime_factor(self) -> float:
        """Sim seconds per wall second between the first and the last answer."""
        if self.first_answer is None or self.last_answer is self.first_answer:
            return float("nan")
        sim_s = (self.last_answer[0] - self.first_answer[0]) * 1e-9
        wall_s = self.last_answer[1] - self.first_answer[1]
        return sim_s / wall_s if wall_s > 0 else float("inf")
