"""Schema of ``config/policy.yaml`` (loaded with ``ascento_core.config``; errors name the key)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ascento_core.config import field, load_config_file, non_negative, one_of, positive
from ascento_core.paths import config_file
from ascento_core.realtime import CPU_LATENCY_HELP, NOT_REQUESTED, check_cpu_latency_us


def _unit_quaternion(q):
    if len(q) != 4:
        return "must have 4 values (w, x, y, z)"
    norm = float(np.linalg.norm(q))
    return None if abs(norm - 1.0) < 1e-6 else f"must be a unit quaternion (norm {norm:.6f})"


def _period_count(x):
    return None if x >= 1 else "must be >= 1 control period"


@dataclass
class ImuSettings:
    mounting_rotation_wxyz: list[float] = field(
        [1.0, 0.0, 0.0, 0.0],
        "rotation of imu_link in base_link (w, x, y, z): IMU readings are rotated into the base "
        "frame with it", check=_unit_quaternion)
    orientation_fallback: str = field(
        "accelerometer",
        "when the IMU reports no orientation (orientation_covariance[0] = -1): 'accelerometer' "
        "takes gravity as minus the measured specific force (exact only when the base does not "
        "accelerate); 'refuse' treats it as a fault and stays in DAMPING",
        check=one_of("accelerometer", "refuse"))


@dataclass
class SafetySettings:
    stale_after_periods: float = field(
        3.0, "IMU or joint_states older than this many control periods -> DAMPING",
        check=_period_count)
    tilt_limit_rad: float = field(
        0.9, "fall detection: angle between the base z axis and up beyond this -> DAMPING",
        check=positive)
    stand_up_time_s: float = field(
        2.0, "soft start: targets blend from the measured pose to the default pose over this "
        "time (the same torque as ramping kp from 0)", check=positive)
    teleop_hold_after_s: float = field(
        0.5, "no goal_pose for this long: the goal becomes 'hold position' (0, 0), heading 0",
        check=positive)
    teleop_stop_after_s: float = field(
        2.0, "no goal_pose for this long: controlled stop (height command lowered to the "
        "contract's minimum over controlled_stop_time_s, then DAMPING)", check=positive)
    controlled_stop_time_s: float = field(
        1.5, "duration of the controlled stop before DAMPING", check=non_negative)
    max_yaw_rate_rad_s: float = field(
        8.0, "spin watchdog: |yaw rate| (IMU angular velocity about up) above this for "
        "max_yaw_rate_time_s while RUNNING -> DAMPING (actors up to ascento_stairs_v9 spin at "
        "~14 rad/s, docs/training.md); 0 = off", check=non_negative)
    max_yaw_rate_time_s: float = field(
        0.5, "spin watchdog: how long the yaw rate may stay above max_yaw_rate_rad_s",
        check=positive)

    def validate(self):
        if self.teleop_stop_after_s <= self.teleop_hold_after_s:
            return "teleop_stop_after_s: must be > teleop_hold_after_s"
        return None


@dataclass
class PolicySettings:
    model_path: str = field(
        "", "actor file: TorchScript (.pt/.jit/.ts) or ONNX (.onnx); relative paths are taken "
        "from the models/ tree (ascento_core.paths.models_dir()); '' = none configured (the "
        "CLI's --model then is required)")
    metadata_path: str = field(
        "", "the actor's metadata.json; '' = metadata.json beside model_path")
    mode: str = field(
        "normal", "'normal' commands the motors; 'shadow' runs the policy on live data, "
        "publishes what it would command on policy/shadow_joint_commands and never publishes "
        "joint_commands", check=one_of("normal", "shadow"))
    joint_velocity_source: str = field(
        "contract", "'contract' (what the actor was trained with), 'finite_difference' "
        "(position change over the last control period, as on the paper's robot) or "
        "'measured' (joint_states.velocity)",
        check=one_of("contract", "finite_difference", "measured"))
    heading_hold: bool = field(
        True, "at rest (goal 0, 0 and heading error 0, as the joystick's sticks at rest send) "
        "feed the actor the heading error to the yaw the IMU read when the sticks came to rest, "
        "as training's hold-position goals are fixed in the world (ascento_policy.heading_hold); "
        "false = pass the command's heading error 0 through")
    auto_start: bool = field(
        False, "request STAND_UP as soon as sensors are fresh (sim runs, benchmarks); on the "
        "robot leave false and call policy/start")
    warmup_inferences: int = field(
        20, "inferences run at startup before the loop (first calls are slow)", check=positive)
    diagnostics_period_s: float = field(1.0, "period of /diagnostics", check=positive)
    realtime_thread_priority: int = field(
        0, "SCHED_FIFO priority of the process, set before rclpy starts its threads so that "
        "they all inherit it (0 = leave the default scheduler; needs CAP_SYS_NICE)",
        check=non_negative)
    realtime_cpu_latency_us: int = field(NOT_REQUESTED, CPU_LATENCY_HELP,
                                         check=check_cpu_latency_us)
    realtime_guard_s: float = field(
        0.002, "realtime loop: callbacks stop this long before each deadline so that none is "
        "running when a tick is due (messages arriving then wait for the tick to finish)",
        check=non_negative)
    realtime_prewarm_lead_s: float = field(
        0.001, "realtime loop: this long before each deadline, rehearse the tick (observation and "
        "inference on the latest samples, no state change, nothing published) so that the tick "
        "finds its code and weights in the CPU caches; 0 = off", check=non_negative)
    imu: ImuSettings = field(ImuSettings(), "IMU mounting and fallback")
    safety: SafetySettings = field(SafetySettings(), "safety state machine thresholds")


def default_config_path() -> Path:
    return config_file("ascento_policy", "policy.yaml")


def load_settings(path: Path | None = None, overrides: dict | None = None) -> PolicySettings:
    return load_config_file(PolicySettings, path or default_config_path(), section="policy",
                            overrides=overrides)
