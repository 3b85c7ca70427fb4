"""Configuration schema of the simulated robot (``config/sim.yaml``), loaded via ascento_core.config.

Every key has its help text here; ``ascento sim --help-config`` prints them. Bad values fail at
startup naming the dotted key.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ascento_core.config import (
    ConfigError,
    field,
    in_range,
    load_config_file,
    non_negative,
    one_of,
    positive,
)
from ascento_core.paths import config_file
from ascento_core.realtime import CPU_LATENCY_HELP, NOT_REQUESTED, check_cpu_latency_us

CLOCK_MODES = ("realtime", "lockstep")


def _three_non_negative(values):
    if len(values) != 3:
        return f"must have 3 entries (x, y, z), got {len(values)}"
    return None if all(v >= 0 for v in values) else "entries must be >= 0"


def _three(values):
    return None if len(values) == 3 else f"must have 3 entries (x, y, z), got {len(values)}"


@dataclass
class TerrainConfig:
    kind: str = field("flat", "terrain kind of ascento_core.terrain.make_terrain")
    params: dict[str, Any] = field({}, "parameters of that terrain kind (make_terrain **params)")


@dataclass
class SpawnConfig:
    x_m: float = field(0.0, "spawn position x in the world frame, m")
    y_m: float = field(0.0, "spawn position y in the world frame, m")
    yaw_rad: float = field(0.0, "spawn heading about world z, rad")
    pitch_rad: float = field(0.0, "spawn pitch about the base y axis (nose down > 0), rad",
                             check=in_range(-1.5, 1.5))
    roll_rad: float = field(0.0, "spawn roll about the base x axis, rad", check=in_range(-1.5, 1.5))
    clearance_m: float = field(0.002, "gap between wheels and the terrain surface at spawn, m",
                               check=in_range(0.0, 0.5))
    hold_until_active_command: bool = field(
        True, "after each (re)spawn the base is held at the spawn pose, as a person or a stand "
        "holds the robot, until the first command that is not damping arrives (the joints move "
        "freely); false: a robot in damping falls over within ~1.5 s, which a start request "
        "racing a fast lockstep sim then meets")


@dataclass
class PushConfig:
    enabled: bool = field(False, "random base velocity kicks (push disturbances)")
    interval_min_s: float = field(2.0, "shortest time between two pushes, s (sim time)",
                                  check=positive)
    interval_max_s: float = field(3.0, "longest time between two pushes, s (sim time)",
                                  check=positive)
    max_speed_m_s: float = field(0.5, "largest horizontal velocity added to the base, m/s",
                                 check=non_negative)

    def validate(self):
        if self.interval_max_s < self.interval_min_s:
            return "interval_max_s: must be >= interval_min_s"
        return None


@dataclass
class ImuConfig:
    frame_id: str = field("imu_link", "frame_id of the imu messages")
    gyro_noise_std_rad_s: float = field(0.0, "white noise on each gyro axis, rad/s",
                                        check=non_negative)
    accel_noise_std_m_s2: float = field(0.0, "white noise on each accelerometer axis, m/s^2",
                                        check=non_negative)
    orientation_noise_std_rad: float = field(0.0, "white rotation noise on the orientation, "
                                             "per axis, rad", check=non_negative)
    gyro_bias_rad_s: list[float] = field([0.0, 0.0, 0.0], "constant gyro bias (x, y, z), rad/s",
                                         check=_three)
    accel_bias_m_s2: list[float] = field([0.0, 0.0, 0.0], "constant accelerometer bias, m/s^2",
                                         check=_three)
    gyro_bias_random_std_rad_s: float = field(0.0, "std of an extra gyro bias drawn per "
                                              "episode, rad/s", check=non_negative)
    accel_bias_random_std_m_s2: float = field(0.0, "std of an extra accelerometer bias drawn "
                                              "per episode, m/s^2", check=non_negative)
    orientation_covariance_diag: list[float] = field(
        [1e-4, 1e-4, 1e-4], "diagonal of the orientation covariance, rad^2",
        check=_three_non_negative)
    angular_velocity_covariance_diag: list[float] = field(
        [1e-5, 1e-5, 1e-5], "diagonal of the angular velocity covariance, (rad/s)^2",
        check=_three_non_negative)
    linear_acceleration_covariance_diag: list[float] = field(
        [1e-3, 1e-3, 1e-3], "diagonal of the linear acceleration covariance, (m/s^2)^2",
        check=_three_non_negative)


@dataclass
class SimConfig:
    clock_mode: str = field("realtime", "realtime (paced to wall time) or lockstep (/clock, "
                            "waits for the controller each period)", check=one_of(*CLOCK_MODES))
    seed: int = field(0, "seed of terrain, noise, pushes: a lockstep run is deterministic in it")
    sensor_rate_hz: float = field(250.0, "imu and joint_states rate, Hz; the sensor period must "
                                  "be a whole number of physics steps", check=positive)
    control_rate_hz: float = field(50.0, "policy period the lockstep waits on, Hz; a whole "
                                   "number of sensor periods", check=positive)
    ground_truth_rate_hz: float = field(50.0, "sim_ground_truth/odom and contacts rate, Hz; a "
                                        "whole number of sensor periods", check=positive)
    diagnostics_period_s: float = field(1.0, "period of /diagnostics, s (node clock)",
                                        check=positive)
    command_timeout_s: float = field(0.1, "no valid command for this long (sim time) -> damping",
                                     check=positive)
    lockstep_wait_timeout_s: float = field(1.0, "lockstep: wall-clock wait for the period's "
                                           "command before stepping on without it, s",
                                           check=positive)
    lockstep_resend_after_s: float = field(0.05, "lockstep: re-send the period's last imu + "
                                           "joint_states sample after this long without the "
                                           "command (a best-effort sample can be lost, e.g. "
                                           "while the reader is still discovering the sim), s",
                                           check=positive)
    lockstep_start_wait_s: float = field(30.0, "lockstep: wall time to wait for a controller "
                                         "(joint_states subscribed, joint_commands "
                                         "published) before the first period, s", check=positive)
    actuator_latency_s: float = field(0.0, "delay from command to motor torque, s; a whole "
                                      "number of physics steps", check=non_negative)
    cpu_latency_us: int = field(NOT_REQUESTED, CPU_LATENCY_HELP, check=check_cpu_latency_us)
    fixed_base: bool = field(False, "weld the base in place (no free joint): leg tests")
    friction: float | None = field(None, "sliding friction of every geom (null = the model's)",
                                   check=lambda v: None if v is None or v > 0 else "must be > 0")
    terrain: TerrainConfig = field(TerrainConfig(), "terrain of the episode")
    spawn: SpawnConfig = field(SpawnConfig(), "spawn pose; z follows the terrain height")
    pushes: PushConfig = field(PushConfig(), "random base velocity kicks")
    imu: ImuConfig = field(ImuConfig(), "IMU noise, bias, covariances")

    def validate(self):
        if self.lockstep_resend_after_s >= self.lockstep_wait_timeout_s:
            return "lockstep_resend_after_s: must be < lockstep_wait_timeout_s"
        return None


def default_config_path() -> Path:
    return config_file("ascento_sim_bridge", "sim.yaml")


def parse_overrides(assignments: list[str] | None) -> dict:
    """``["a.b=1", "c=lockstep"]`` -> nested mapping; values parsed as YAML scalars."""
    result: dict = {}
    for text in assignments or []:
        if "=" not in text:
            raise ConfigError(f"--set {text!r}: expected KEY=VALUE")
        key, raw = text.split("=", 1)
        node = result
        parts = key.strip().split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = yaml.safe_load(raw)
    return result


def load_sim_config(path: Path | None = None, overrides: dict | None = None) -> SimConfig:
    return load_config_file(SimConfig, path or default_config_path(), section="sim",
                            overrides=overrides)
