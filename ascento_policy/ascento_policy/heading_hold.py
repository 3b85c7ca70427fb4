"""Hold the heading the robot had when the sticks came to rest (pure, no ROS).

Why: in training, a "hold position" goal is fixed in the world, heading included (the goal
heading of a hold-position episode and of the hold before a hold-then-go is a world yaw), so the
actor sees its own yaw drift as a growing heading error and is rewarded for turning back
(reward ``hold_heading``). The joystick at rest sends heading error 0 on every heartbeat, which
hides that drift from the actor: after a 2 s hold ascento_stairs_v12 stood a median 0.34 rad off
the step it was about to climb (docs/training.md, "`runs/a26`"). At rest this module therefore
replaces the command's heading error with ``wrap(held yaw - yaw)``, the held yaw latched from
the IMU on the first tick at rest, as training defines it.

"At rest" is the teleop's exact hold command: goal (0, 0) and heading error 0 (the mapping's
dead zone and the deadman produce exact zeros, as do the policy's teleop-loss hold and
controlled stop). Any other command passes through and releases the latch.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ascento_policy.observation import TeleopCommand


@dataclass
class HeadingHoldCounters:
    latched: int = 0  # times a held yaw was taken (each time the sticks came to rest)
    no_yaw: int = 0  # ticks at rest without an IMU orientation: heading error 0 passed through


class HeadingHold:
    def __init__(self, enabled: bool = True):
        self.enabled = bool(enabled)
        self.held_yaw_rad: float | None = None
        self.counters = HeadingHoldCounters()

    @staticmethod
    def at_rest(teleop: TeleopCommand) -> bool:
        if teleop.heading_error_rad != 0.0:
            return False
        goal = teleop.goal_xy_m
        return bool(goal[0] == 0.0 and goal[1] == 0.0)

    def resolve(self, teleop: TeleopCommand,
                read_yaw_rad: Callable[[], float | None]) -> TeleopCommand:
        """The command the observation is built from. ``read_yaw_rad`` returns the base yaw
        from the IMU's orientation, None when the IMU reports none (the accelerometer fallback
        knows no yaw); it is called only at rest, so that a moving command costs no yaw."""
        if not self.enabled:
            return teleop
        if not self.at_rest(teleop):
            self.held_yaw_rad = None
            return teleop
        yaw_rad = read_yaw_rad()
        if yaw_rad is None or not math.isfinite(yaw_rad):
            self.counters.no_yaw += 1
            self.held_yaw_rad = None
            return teleop
        if self.held_yaw_rad is None:
            self.held_yaw_rad = float(yaw_rad)
            self.counters.latched += 1
        # ascento_core.math3d.wrap_angle in plain floats: a tenth of its cost, once per tick.
        error = (self.held_yaw_rad - yaw_rad + math.pi) % (2.0 * math.pi) - math.pi
        # The constructor, not dataclasses.replace: a third of the cost, once per tick at rest.
        return TeleopCommand(teleop.goal_xy_m, error, teleop.height_command_m, teleop.stair_mode)

    def release(self) -> None:
        """Forget the held yaw (policy not running: the robot may be carried or turned)."""
        self.held_yaw_rad = None
