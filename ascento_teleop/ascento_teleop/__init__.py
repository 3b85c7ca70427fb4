"""Joystick teleop for Ascento (pure core: joystick.py, mapping.py; ROS wrapper: node.py)."""
