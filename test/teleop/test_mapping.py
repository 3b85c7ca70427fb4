"""Teleop mapping: hold position at rest, deadman, edge-triggered toggles, validated config."""
import pytest

from ascento_core.config import ConfigError, load_config
from ascento_core.paths import config_file
from ascento_core.robot import load_robot
from ascento_teleop.mapping import TeleopConfig, TeleopMapper, apply_deadzone
from ascento_teleop.node import load_teleop_config

NUM_AXES, NUM_BUTTONS = 8, 11


def _mapper(**overrides):
    config = load_config(TeleopConfig, overrides)
    robot = load_robot()
    return config, TeleopMapper(config, robot.height_command_range_m, robot.default_base_height_m)


def _buttons(*held):
    return [i in held for i in range(NUM_BUTTONS)]


def test_shipped_config_loads():
    config = load_teleop_config(str(config_file("ascento_teleop", "teleop.yaml")))
    assert config.device_format == "js" and config.deadman_button == 4


def test_stick_at_rest_is_hold_position():
    config, mapper = _mapper()
    cmd = mapper.update([0.0] * NUM_AXES, _buttons(config.deadman_button))
    assert (cmd.goal_x_m, cmd.goal_y_m, cmd.heading_error_rad) == (0.0, 0.0, 0.0)
    assert cmd.height_m == pytest.approx(load_robot().default_base_height_m)


def test_full_forward_with_deadman_and_without():
    config, mapper = _mapper()
    axes = [0.0] * NUM_AXES
    axes[config.forward_axis.index] = -1.0  # stick up reads negative on Linux
    axes[config.yaw_axis.index] = 0.5
    cmd = mapper.update(axes, _buttons(config.deadman_button))
    assert cmd.goal_x_m == pytest.approx(config.max_goal_distance_m)
    expected_yaw = -apply_deadzone(0.5, config.deadzone) * config.max_heading_error_rad
    assert cmd.heading_error_rad == pytest.approx(expected_yaw)
    released = mapper.update(axes, _buttons())
    assert (released.goal_x_m, released.heading_error_rad, released.deadman_held) == (0.0, 0.0, False)


def test_deadzone_rescales():
    assert apply_deadzone(0.05, 0.1) == 0.0
    assert apply_deadzone(1.0, 0.1) == pytest.approx(1.0)
    assert apply_deadzone(-0.55, 0.1) == pytest.approx(-0.5)


def test_stair_mode_toggles_on_press_edges_only():
    config, mapper = _mapper()
    axes = [0.0] * NUM_AXES
    b = config.stair_mode_button
    states = [mapper.update(axes, _buttons(*held)).stair_mode for held in [(), (b,), (b,), (b,), (), (b,)]]
    assert states == [False, True, True, True, True, False]


def test_estop_start_stop_are_edges():
    config, mapper = _mapper()
    axes = [0.0] * NUM_AXES
    first = mapper.update(axes, _buttons(config.estop_button))
    held = mapper.update(axes, _buttons(config.estop_button))
    assert first.estop_pressed and not held.estop_pressed
    assert mapper.update(axes, _buttons(config.start_button)).start_pressed
    assert mapper.update(axes, _buttons(config.stop_button)).stop_pressed


def test_height_buttons_step_and_clamp_at_the_robot_range():
    config, mapper = _mapper()
    lo, hi = load_robot().height_command_range_m
    axes = [0.0] * NUM_AXES
    up = config.height_up_button
    start = mapper.height_m
    cmd = mapper.update(axes, _buttons(up))
    assert cmd.height_m == pytest.approx(start + config.height_step_m)
    for _ in range(40):
        mapper.update(axes, _buttons())
        cmd = mapper.update(axes, _buttons(up))
    assert cmd.height_m == pytest.approx(hi) and cmd.height_clamped
    assert mapper.height_clamp_count > 0
    assert cmd.height_m >= lo


@pytest.mark.parametrize("overrides, message", [
    ({"estop_button": 4}, "estop_button: button 4 is already deadman_button"),
    ({"stair_mode_button": 20}, r"stair_mode_button: 20 outside 0..10"),
    ({"yaw_axis": {"index": 9}}, "yaw_axis.index: 9 >= num_axes 8"),
    ({"yaw_axis": {"index": 1}}, "the same axis used twice"),
    ({"deadzone": 0.7}, "deadzone: must be within"),
    ({"device_format": "hid"}, "device_format: must be one of"),
    ({"device_format": "evdev", "evdev_axis_min": [0]}, "lengths differ"),
    ({"buttons": 3}, "buttons: unknown key"),
])
def test_bad_config_names_the_key(overrides, message):
    with pytest.raises(ConfigError, match=message):
        load_config(TeleopConfig, overrides)


def test_initial_height_outside_range_is_refused():
    with pytest.raises(ValueError, match="initial_height_m"):
        _mapper(initial_height_m=0.9)
