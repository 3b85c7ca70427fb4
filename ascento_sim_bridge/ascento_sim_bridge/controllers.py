"""Scripted controllers for the demo, the benchmark and the tests (pure: no rclpy, no MuJoCo).

They see only what the policy node sees (IMU and joint states) and answer a JointCommand, so
they exercise the robot interface exactly as the learned policy will. They are not the project's
controller (that is the policy); they show the twin is physically credible.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ascento_core.joint_command import JointCommand
from ascento_core.math3d import projected_gravity
from ascento_core.robot import RobotSpec

WHEEL_RADIUS_M = 0.1  # of the twin's wheel geoms; only the demo's speed estimate uses it


@dataclass
class RobotReading:
    """One synchronized sample of the robot's own sensors (joint order)."""

    stamp_ns: int
    orientation_wxyz: np.ndarray
    angular_velocity_rad_s: np.ndarray
    joint_position_rad: np.ndarray
    joint_velocity_rad_s: np.ndarray


def base_pitch_rad(orientation_wxyz: np.ndarray) -> float:
    """Pitch about the base y axis from the IMU's gravity direction (nose down positive)."""
    gravity = projected_gravity(orientation_wxyz)
    return float(np.arctan2(gravity[0], -gravity[2]))


class HoldController:
    """Default pose on the legs, wheels at rest: the minimal controller answering every period."""

    def __init__(self, robot: RobotSpec):
        self.command = JointCommand.hold(robot)

    def __call__(self, reading: RobotReading) -> JointCommand:
        return self.command


class BalanceController:
    """Wheeled-inverted-pendulum balance on the wheel velocity targets (a hand-tuned linear law:
    pitch, pitch rate, forward speed, travelled distance -> wheel torque, sent as a velocity
    target ``qd + torque/kd``), legs following a height schedule.

    ``height_schedule``: (time_s, knee scale) breakpoints; knee scale 1 = default pose, < 1
    stretches the legs (taller), > 1 crouches. The hips keep the wheels under the base.
    """

    def __init__(self, robot: RobotSpec, gains=(45.0, 6.0, 2.0, 12.0),
                 height_schedule=((0.0, 1.0),), control_period_s: float = 0.02):
        self.robot = robot
        self.gains = gains
        self.schedule = tuple(height_schedule)
        self.period_s = control_period_s
        self.distance_m = 0.0
        self.start_ns: int | None = None
        wheels = [i for i, j in enumerate(robot.joints) if j.control == "velocity"]
        self.wheels = np.array(wheels)
        self.knees = np.array([robot.index("left_knee"), robot.index("right_knee")])
        self.hips = np.array([robot.index("left_hip"), robot.index("right_hip")])

    def knee_scale(self, time_s: float) -> float:
        times = [t for t, _ in self.schedule]
        scales = [s for _, s in self.schedule]
        return float(np.interp(time_s, times, scales))

    def __call__(self, reading: RobotReading) -> JointCommand:
        if self.start_ns is None:
            self.start_ns = reading.stamp_ns
        time_s = (reading.stamp_ns - self.start_ns) * 1e-9
        pitch = base_pitch_rad(reading.orientation_wxyz)
        pitch_rate = float(reading.angular_velocity_rad_s[1])
        wheel_speed = float(np.mean(reading.joint_velocity_rad_s[self.wheels]))
        forward_speed = WHEEL_RADIUS_M * (wheel_speed + pitch_rate)
        self.distance_m += forward_speed * self.period_s
        k_pitch, k_rate, k_speed, k_distance = self.gains
        torque = (k_pitch * pitch + k_rate * pitch_rate + k_speed * forward_speed
                  + k_distance * self.distance_m)
        kd = self.robot.kd[self.wheels]
        wheel_target = reading.joint_velocity_rad_s[self.wheels] + torque / kd
        velocity = np.zeros(self.robot.num_joints)
        velocity[self.wheels] = np.clip(wheel_target, -self.robot.speed_limit_rad_s[self.wheels],
                                        self.robot.speed_limit_rad_s[self.wheels])
        position = self.robot.default_position_rad.copy()
        scale = self.knee_scale(time_s)
        position[self.knees] *= scale
        position[self.hips] = -0.5 * position[self.knees]  # wheels stay under the hips
        return JointCommand(position_rad=position, velocity_rad_s=velocity,
                            effort_nm=np.zeros(self.robot.num_joints))
