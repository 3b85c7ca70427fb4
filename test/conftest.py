"""Test-session isolation for ROS 2: a random domain and localhost-only discovery.

Set before any test imports rclpy, and inherited by every process a test starts, so that parallel
runs on one machine never see each other's topics.
"""
import os
import random

os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 101))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
# MuJoCo rendering without a display; tests that render say so themselves.
os.environ.setdefault("MUJOCO_GL", "egl")
