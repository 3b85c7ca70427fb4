"""Simulated Ascento: MuJoCo twin behind the real robot's ROS interfaces (docs/interfaces.md)."""
