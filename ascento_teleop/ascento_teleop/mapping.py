"""Joystick state -> teleop command (pure). Edge-triggered buttons, deadman, validated config.

Stick at rest means "hold position": goal (0, 0) and heading error 0, which is what the actor saw
in training for a goal at its own position. Full deflection puts the goal ``max_goal_distance_m``
away (the observation clips the goal direction at 1 m anyway), so stick deflection reads as a
position command that feels like a velocity command, as the paper describes.
"""
from __future__ import annotations

from dataclasses import dataclass

from ascento_core.config import field, in_range, non_negative, one_of, positive


@dataclass
class AxisConfig:
    index: int = field(0, "joystick axis index (after evdev code mapping)", check=non_negative)
    invert: bool = field(False, "flip the sign (Linux reports stick-up as negative)")


@dataclass
class TeleopConfig:
    device_path: str = field("/dev/input/js0", "joystick device (jsN for 'js', eventN for 'evdev')")
    device_format: str = field("js", "byte format of the device", check=one_of("js", "evdev"))
    num_axes: int = field(8, "axes the mapping may use", check=positive)
    num_buttons: int = field(11, "buttons the mapping may use", check=positive)
    evdev_axis_codes: list[int] = field([0, 1, 2, 3, 4, 5, 16, 17],
                                        "evdev ABS codes, in axis-index order")
    evdev_axis_min: list[int] = field([-32768, -32768, 0, -32768, -32768, 0, -1, -1],
                                      "evdev raw minimum per axis")
    evdev_axis_max: list[int] = field([32767, 32767, 1023, 32767, 32767, 1023, 1, 1],
                                      "evdev raw maximum per axis")
    evdev_button_codes: list[int] = field(
        [0x130, 0x131, 0x134, 0x133, 0x136, 0x137, 0x13A, 0x13B, 0x13C, 0x13D, 0x13E],
        "evdev KEY codes in button-index order (default: the joystick API's Xbox order)")
    publish_rate_hz: float = field(20.0, "goal_pose heartbeat rate; the policy treats silence as "
                                   "teleop loss", check=in_range(5.0, 200.0))
    reconnect_period_s: float = field(1.0, "retry period after the device is lost", check=positive)
    forward_axis: AxisConfig = field(AxisConfig(1, True), "stick axis for the goal's x (forward)")
    lateral_axis: AxisConfig = field(AxisConfig(0, True), "stick axis for the goal's y (left)")
    yaw_axis: AxisConfig = field(AxisConfig(3, True), "stick axis for the heading error (left)")
    deadzone: float = field(0.08, "stick deflection below this reads as zero",
                            check=in_range(0.0, 0.5))
    max_goal_distance_m: float = field(1.0, "goal distance at full deflection", check=positive)
    max_heading_error_rad: float = field(0.8, "heading error at full deflection",
                                         check=in_range(0.0, 3.14159))
    height_step_m: float = field(0.02, "height change per press of the height buttons",
                                 check=positive)
    initial_height_m: float = field(0.0, "height command at start; 0 = the model's default "
                                    "base height", check=non_negative)
    deadman_button: int = field(4, "hold to move (LB); released = hold position; -1 = no deadman")
    stair_mode_button: int = field(2, "toggles stair mode on press (X)", check=non_negative)
    estop_button: int = field(1, "e-stop on press (B)", check=non_negative)
    start_button: int = field(7, "reset e-stop and start the policy (START)", check=non_negative)
    stop_button: int = field(6, "stop the policy into damping (BACK)", check=non_negative)
    height_up_button: int = field(3, "raise the height command (Y)", check=non_negative)
    height_down_button: int = field(0, "lower the height command (A)", check=non_negative)

    def validate(self) -> str | None:
        for key in ("forward_axis", "lateral_axis", "yaw_axis"):
            if getattr(self, key).index >= self.num_axes:
                return f"{key}.index: {getattr(self, key).index} >= num_axes {self.num_axes}"
        axes = [self.forward_axis.index, self.lateral_axis.index, self.yaw_axis.index]
        if len(set(axes)) != len(axes):
            return f"forward_axis/lateral_axis/yaw_axis: the same axis used twice ({axes})"
        buttons = {key: getattr(self, key) for key in (
            "deadman_button", "stair_mode_button", "estop_button", "start_button", "stop_button",
            "height_up_button", "height_down_button")}
        seen: dict[int, str] = {}
        for key, index in buttons.items():
            if key == "deadman_button" and index == -1:
                continue
            if not 0 <= index < self.num_buttons:
                return f"{key}: {index} outside 0..{self.num_buttons - 1} (num_buttons)"
            if index in seen:
                return f"{key}: button {index} is already {seen[index]}"
            seen[index] = key
        if self.device_format == "evdev":
            if not (len(self.evdev_axis_codes) == len(self.evdev_axis_min) == len(self.evdev_axis_max)):
                return "evdev_axis_codes/evdev_axis_min/evdev_axis_max: lengths differ"
            if len(self.evdev_axis_codes) < self.num_axes:
                return f"evdev_axis_codes: {len(self.evdev_axis_codes)} codes < num_axes {self.num_axes}"
            if len(self.evdev_button_codes) < self.num_buttons:
                return (f"evdev_button_codes: {len(self.evdev_button_codes)} codes < num_buttons "
                        f"{self.num_buttons}")
            for i, (lo, hi) in enumerate(zip(self.evdev_axis_min, self.evdev_axis_max)):
                if hi <= lo:
                    return f"evdev_axis_max[{i}]: must be > evdev_axis_min[{i}]"
        return None


@dataclass
class TeleopCommand:
    goal_x_m: float
    goal_y_m: float
    heading_error_rad: float
    height_m: float
    stair_mode: bool
    deadman_held: bool
    estop_pressed: bool  # edges: true only on the update that saw the press
    start_pressed: bool
    stop_pressed: bool
    height_clamped: bool  # a height button asked beyond the robot's range


def apply_deadzone(value: float, deadzone: float) -> float:
    """Zero inside the deadzone, then rescaled so full deflection is still 1."""
    magnitude = abs(value)
    if magnitude <= deadzone:
        return 0.0
    return (magnitude - deadzone) / (1.0 - deadzone) * (1.0 if value > 0 else -1.0)


class TeleopMapper:
    def __init__(self, config: TeleopConfig, height_range_m: tuple[float, float],
                 default_height_m: float):
        self.config = config
        self.height_range_m = height_range_m
        start = config.initial_height_m or default_height_m
        lo, hi = height_range_m
        if not lo <= start <= hi:
            raise ValueError(f"initial_height_m: {start} outside the robot's range {height_range_m}")
        self.height_m = start
        self.stair_mode = False
        self._previous = [False] * config.num_buttons
        self.height_clamp_count = 0

    def _axis(self, axes: list[float], axis: AxisConfig) -> float:
        value = apply_deadzone(axes[axis.index], self.config.deadzone)
        return -value if axis.invert else value

    def update(self, axes: list[float], buttons: list[bool]) -> TeleopCommand:
        c = self.config
        pressed = [now and not before for now, before in zip(buttons, self._previous)]
        self._previous = list(buttons)
        deadman = c.deadman_button == -1 or buttons[c.deadman_button]
        if pressed[c.stair_mode_button]:
            self.stair_mode = not self.stair_mode
        clamped = False
        step = (pressed[c.height_up_button] - pressed[c.height_down_button]) * c.height_step_m
        if step:
            wanted = self.height_m + step
            lo, hi = self.height_range_m
            self.height_m = min(hi, max(lo, wanted))
            clamped = self.height_m != wanted
            self.height_clamp_count += clamped
        if deadman:
            x = self._axis(axes, c.forward_axis) * c.max_goal_distance_m
            y = self._axis(axes, c.lateral_axis) * c.max_goal_distance_m
            yaw = self._axis(axes, c.yaw_axis) * c.max_heading_error_rad
        else:
            x = y = yaw = 0.0
        return TeleopCommand(goal_x_m=x, goal_y_m=y, heading_error_rad=yaw, height_m=self.height_m,
                             stair_mode=self.stair_mode, deadman_held=bool(deadman),
                             estop_pressed=pressed[c.estop_button],
                             start_pressed=pressed[c.start_button],
                             stop_pressed=pressed[c.stop_button], height_clamped=clamped)
