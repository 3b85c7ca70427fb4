"""The QoS profiles of docs/interfaces.md, written once as data.

Every node (sim, CAN driver, policy, teleop, recorder, demo) builds its ``rclpy`` profiles from
these specs with ``rclpy_profile``, so that publishers and subscribers of one topic can never
disagree (a RELIABLE subscriber does not match a BEST_EFFORT publisher: the topic would be
silent). This module itself does not import rclpy; ``rclpy_profile`` does, when a node calls it.

Why each profile:

- ``sensor`` (imu, joint_states, ground truth): BEST_EFFORT, as ROS 2's sensor-data profile.
  A RELIABLE writer costs 37 us per write against 6 us best effort (a burst of 10 writes per
  control period, measured on this machine); a reader that asks BEST_EFFORT also matches a
  RELIABLE publisher (e.g. a third-party IMU driver). Depth 10 keeps two control periods of
  250 Hz samples, so a reader that is late by one period still finds the period's sample.
- ``command`` (joint_commands, goal_pose, ...): RELIABLE, depth 5. One write per period; in
  lockstep a lost command would be a waited-out period.
- ``latched``: RELIABLE + TRANSIENT_LOCAL, depth 1: late joiners get the current value.
- ``clock``: RELIABLE, depth 1, as ros2's ``/clock``.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QosSpec:
    reliability: str  # "reliable" | "best_effort"
    depth: int  # KEEP_LAST depth
    durability: str  # "volatile" | "transient_local"


QOS_SPECS: dict[str, QosSpec] = {
    "sensor": QosSpec("best_effort", 10, "volatile"),
    "command": QosSpec("reliable", 5, "volatile"),
    "latched": QosSpec("reliable", 1, "transient_local"),
    "clock": QosSpec("reliable", 1, "volatile"),
}


def rclpy_profile(name: str, depth: int | None = None):
    """The ``rclpy.qos.QoSProfile`` of profile ``name`` (optionally another KEEP_LAST depth)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    try:
        spec = QOS_SPECS[name]
    except KeyError:
        raise KeyError(f"unknown QoS profile '{name}' (known: {', '.join(QOS_SPECS)})") from None
    return QoSProfile(
        reliability={"reliable": ReliabilityPolicy.RELIABLE,
                     "best_effort": ReliabilityPolicy.BEST_EFFORT}[spec.reliability],
        history=HistoryPolicy.KEEP_LAST, depth=spec.depth if depth is None else depth,
        durability={"volatile": DurabilityPolicy.VOLATILE,
                    "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}[spec.durability])
