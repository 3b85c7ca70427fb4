"""The full-stack demo's scripted operator and its monitor (pure: arrays and dataclasses).

The operator plays the teleop's part from the ground truth (a scripted operator may look at
the robot from outside): first "hold position", then a goal on top of the step with stair mode
on, recomputed relative to the robot at every heartbeat, as a person steering the stick toward
a fixed spot would. The monitor turns the ground truth into the table and the verdict.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ascento_core.math3d import projected_gravity, yaw_from_quat
from ascento_core.observation import goal_direction, heading_error
from ascento_core.terrain import Terrain, support_height_m

from ascento_bringup.settings import DemoConfig

HOLD, CLIMB, DONE = "hold", "climb", "done"

# Sequence times are differences of float stamps (sim time of ~1e3 s minus a start time), so a
# sample meant for t = 3.0 s can arrive as 2.9999999. Phase boundaries and table rows use the
# same tolerance, so the row printed "at 3.0" is in the phase that starts at 3.0.
TIME_TOLERANCE_S = 1e-6


@dataclass
class TeleopCommand:
    """One goal_pose heartbeat (+ the stair_mode it goes with)."""

    phase: str
    goal_xy_m: tuple[float, float]    # goal relative to the robot, base_yaw frame
    height_m: float                   # goal_pose position.z
    heading_error_rad: float          # goal_pose orientation (a yaw rotation)
    stair_mode: bool


@dataclass
class GroundTruthSample:
    t_s: float                        # sim seconds since the sequence started
    position_m: np.ndarray            # (3,) base position, world
    orientation_wxyz: np.ndarray      # (4,) world -> base


def base_pitch_and_tilt_rad(orientation_wxyz: np.ndarray) -> tuple[float, float]:
    """Pitch about the base y axis (nose down > 0) and the base z axis' angle from world z."""
    gravity = projected_gravity(np.asarray(orientation_wxyz, dtype=np.float64))
    pitch = math.atan2(gravity[0], -gravity[2])
    tilt = math.acos(float(np.clip(-gravity[2], -1.0, 1.0)))
    return pitch, tilt


class GoalScript:
    """Phase and teleop command at a sequence time, from the robot's ground-truth pose."""

    def __init__(self, config: DemoConfig, default_height_m: float):
        self.config = config
        self.height_m = config.height_command_m if config.height_command_m is not None \
            else default_height_m
        self.goal_world_xy = np.array([config.goal_x_m, config.goal_y_m])

    def phase_at(self, t_s: float) -> str:
        if t_s + TIME_TOLERANCE_S < self.config.hold_s:
            return HOLD
        if t_s + TIME_TOLERANCE_S < self.config.sequence_s():
            return CLIMB
        return DONE

    def command(self, t_s: float, position_m: np.ndarray, orientation_wxyz: np.ndarray
                ) -> TeleopCommand:
        phase = self.phase_at(t_s)
        if phase == HOLD:
            return self.hold_command()
        yaw = float(yaw_from_quat(np.asarray(orientation_wxyz, dtype=np.float64)))
        # Unclipped: goal_pose carries the true relative goal; the policy clips it (counted).
        relative = goal_direction(self.goal_world_xy, np.asarray(position_m[:2]), np.array(yaw),
                                  clip_m=math.inf)
        error = float(heading_error(self.config.goal_yaw_rad, yaw))
        # After the sequence the operator keeps steering to the goal: the robot is never left
        # without a heartbeat while the stack shuts down.
        return TeleopCommand(phase, (float(relative[0]), float(relative[1])), self.height_m,
                             error, True)

    def hold_command(self) -> TeleopCommand:
        """Hold position: goal at the robot, heading error 0 (also sent before any ground truth)."""
        return TeleopCommand(HOLD, (0.0, 0.0), self.height_m, 0.0, self.config.hold_stair_mode)

    def distance_to_goal_m(self, position_m: np.ndarray) -> float:
        return float(np.linalg.norm(np.asarray(position_m[:2]) - self.goal_world_xy))


@dataclass
class TableRow:
    t_s: float
    phase: str
    x_m: float
    z_m: float
    pitch_deg: float
    yaw_deg: float
    state: str
    distance_m: float


@dataclass
class Verdict:
    reached: bool
    fell: bool
    finished_because: str
    final_distance_m: float
    min_distance_m: float
    fell_at_s: float | None
    reached_at_s: float | None
    policy_stopped_because: str | None = None

    @property
    def success(self) -> bool:
        return self.reached and not self.fell


@dataclass
class DemoMonitorCore:
    """Feeds on ground-truth samples (and the latest policy state); emits rows; decides."""

    config: DemoConfig
    script: GoalScript
    terrain: Terrain
    rows: list[TableRow] = field(default_factory=list)
    policy_state: str = "?"
    policy_stopped_because: str | None = None  # the policy's reason for DAMPING in the sequence
    finished_because: str | None = None
    fell_at_s: float | None = None
    reached_at_s: float | None = None
    min_distance_m: float = math.inf
    last_distance_m: float = math.nan
    _next_row_s: float = 0.0
    _within_since_s: float | None = None
    _last_t_s: float = -math.inf

    def observe(self, sample: GroundTruthSample) -> TableRow | None:
        """One ground-truth sample; returns the table row it produced, if any."""
        if self.finished_because is not None:
            return None
        t = sample.t_s
        self._last_t_s = t
        position = np.asarray(sample.position_m, dtype=np.float64)
        pitch, tilt = base_pitch_and_tilt_rad(sample.orientation_wxyz)
        yaw = yaw_from_quat(np.asarray(sample.orientation_wxyz, dtype=np.float64))
        ground = float(support_height_m(self.terrain.height_at, np.array(position[0]),
                                        np.array(position[1]), yaw,
                                        self.config.fall_support_reach_m))
        distance = self.script.distance_to_goal_m(position)
        self.last_distance_m = distance
        phase = self.script.phase_at(t)
        if phase != HOLD:
            self.min_distance_m = min(self.min_distance_m, distance)
        c = self.config
        if self.fell_at_s is None and (tilt > c.fall_tilt_rad
                                       or position[2] - ground < c.fall_min_height_m):
            self.fell_at_s = t
        if phase != HOLD and distance <= c.reach_radius_m and self.fell_at_s is None:
            if self._within_since_s is None:
                self._within_since_s = t
            if t - self._within_since_s >= c.settle_s and self.reached_at_s is None:
                self.reached_at_s = self._within_since_s
        elif self.reached_at_s is None:
            self._within_since_s = None
        row = None
        if t + TIME_TOLERANCE_S >= self._next_row_s:
            row = TableRow(t, phase, float(position[0]), float(position[2]), math.degrees(pitch),
                           math.degrees(float(yaw)), self.policy_state, distance)
            self.rows.append(row)
            while self._next_row_s <= t + TIME_TOLERANCE_S:
                self._next_row_s += c.table_period_s
        if self.reached_at_s is not None:
            self.finished_because = "goal reached"
        elif self.fell_at_s is not None and c.end_on_fall and t >= self.fell_at_s + c.fall_linger_s:
            self.finished_because = "fell"
        elif phase == DONE:
            self.finished_because = "sequence complete"
        return row

    def give_up(self, reason: str) -> None:
        if self.finished_because is None:
            self.finished_because = reason

    def verdict(self) -> Verdict:
        return Verdict(reached=self.reached_at_s is not None, fell=self.fell_at_s is not None,
                       finished_because=self.finished_because or "not finished",
                       final_distance_m=self.last_distance_m, min_distance_m=self.min_distance_m,
                       fell_at_s=self.fell_at_s, reached_at_s=self.reached_at_s,
                       policy_stopped_because=self.policy_stopped_because)


TABLE_HEADER = (f"{'t s':>5} {'phase':<5} {'x m':>7} {'z m':>6} {'pitch deg':>9} {'yaw deg':>7} "
                f"{'policy state':<14} {'to goal m':>9}")


def format_row(row: TableRow) -> str:
    return (f"{row.t_s:5.1f} {row.phase:<5} {row.x_m:7.3f} {row.z_m:6.3f} {row.pitch_deg:9.1f} "
            f"{row.yaw_deg:7.1f} {row.state:<14} {row.distance_m:9.3f}")


def format_verdict(verdict: Verdict, config: DemoConfig) -> str:
    closest = (f"{verdict.min_distance_m:.2f} m" if math.isfinite(verdict.min_distance_m)
               else "n/a: the goal phase never started")
    reached = (f"REACHED the goal (within {config.reach_radius_m * 100:.0f} cm at "
               f"t={verdict.reached_at_s:.1f} s)" if verdict.reached else
               f"did NOT reach the goal (closest after the hold {closest}, needs "
               f"{config.reach_radius_m:.2f} m held for {config.settle_s:g} s)")
    fell = f"FELL at t={verdict.fell_at_s:.1f} s" if verdict.fell else "did not fall"
    stopped = (f"; the policy stopped: {verdict.policy_stopped_because}"
               if verdict.policy_stopped_because else "")
    return (f"demo result: {'SUCCESS' if verdict.success else 'FAILURE'}: {reached}; {fell}; "
            f"final distance {verdict.final_distance_m:.2f} m; ended: {verdict.finished_because}"
            f"{stopped}")
