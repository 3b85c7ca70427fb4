"""Joint command parsing, clamping, motor law and watchdog (ascento_core.joint_command)."""
import math

import numpy as np
import pytest

from ascento_core.joint_command import (
    REJECT_REASONS,
    CommandCounters,
    CommandRejected,
    CommandWatchdog,
    JointCommand,
    motor_law,
    parse_joint_command,
    to_message_fields,
)
from ascento_core.robot import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def test_by_name_any_order_maps_into_joint_order(robot):
    names = list(reversed(robot.joint_names))
    position = [0.0, 0.0, 1.0, -0.5, 1.1, -0.4]  # message order: right_wheel first
    velocity = [3.0, -2.0, 0.0, 0.0, 0.0, 0.0]  # right_wheel, left_wheel first
    command = parse_joint_command(names, position, velocity, [], robot)
    np.testing.assert_allclose(command.position_rad, [-0.4, 1.1, -0.5, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(command.velocity_rad_s, [0, 0, 0, 0, -2.0, 3.0])
    np.testing.assert_allclose(command.effort_nm, np.zeros(6))
    assert not command.is_damping and command.clamped_position == 0


def test_empty_position_is_the_damping_command(robot):
    command = parse_joint_command(robot.joint_names, [], [], [], robot)
    assert command.is_damping
    np.testing.assert_array_equal(command.velocity_rad_s, np.zeros(6))


@pytest.mark.parametrize("names, position, velocity, effort, reason", [
    (None, [math.nan] + [0.0] * 5, [], [], "non_finite"),
    (None, [], [0, 0, 0, 0, math.inf, 0], [], "non_finite"),
    (None, [], [], [0, 0, 0, 0, 0, -math.inf], "non_finite"),
    (None, [0.0] * 5, [], [], "bad_length"),
    (None, [], [0.0] * 7, [], "bad_length"),
    (None, [], [], [0.0], "bad_length"),
    ("unknown", [], [], [], "unknown_joint"),
    ("duplicate", [], [], [], "duplicate_joint"),
    ("missing", [], [], [], "missing_joint"),
])
def test_bad_commands_are_rejected_with_a_reason(robot, names, position, velocity, effort, reason):
    all_names = list(robot.joint_names)
    names = {None: all_names, "unknown": all_names[:5] + ["tail_joint"],
             "duplicate": all_names[:5] + [all_names[0]], "missing": all_names[:5]}[names]
    with pytest.raises(CommandRejected) as caught:
        parse_joint_command(names, position, velocity, effort, robot)
    assert caught.value.reason == reason
    counters = CommandCounters()
    counters.reject(caught.value)
    assert counters.rejected[reason] == 1 and counters.rejected_total == 1
    assert set(counters.rejected) == set(REJECT_REASONS)


def test_out_of_range_targets_are_clamped_and_counted(robot):
    position = robot.default_position_rad.copy()
    position[0] = 5.0  # hip above its range
    position[1] = -1.0  # knee below 0
    velocity = np.zeros(6)
    velocity[4] = 1000.0
    command = parse_joint_command(robot.joint_names, position, velocity, [], robot)
    assert command.clamped_position == 2 and command.clamped_velocity == 1
    assert command.position_rad[0] == robot.position_upper_rad[0]
    assert command.position_rad[1] == robot.position_lower_rad[1]
    assert command.velocity_rad_s[4] == robot.speed_limit_rad_s[4]
    counters = CommandCounters()
    counters.count(command)
    assert counters.as_dict()["clamped_position"] == 2 and counters.clamped_velocity == 1


def test_message_fields_round_trip(robot):
    command = JointCommand.hold(robot, velocity_rad_s=[0, 0, 0, 0, 1.5, -1.5])
    fields = to_message_fields(command, robot)
    again = parse_joint_command(fields["name"], fields["position"], fields["velocity"],
                                fields["effort"], robot)
    np.testing.assert_allclose(again.position_rad, command.position_rad)
    np.testing.assert_allclose(again.velocity_rad_s, command.velocity_rad_s)
    assert to_message_fields(JointCommand.damping(robot), robot)["position"] == []


def test_motor_law_is_the_interface_torque_formula(robot):
    rng = np.random.default_rng(3)
    q, qd = rng.normal(size=6), rng.normal(size=6) * 3
    position = robot.default_position_rad + rng.normal(size=6) * 0.1
    velocity, effort = rng.normal(size=6), rng.normal(size=6)
    command = JointCommand(position_rad=position, velocity_rad_s=velocity, effort_nm=effort)
    big = np.full(6, 1e9)
    expected = robot.kp * (position - q) + robot.kd * (velocity - qd) + effort
    np.testing.assert_allclose(motor_law(command, robot).torque(q, qd, big), expected)
    damping_command = JointCommand(position_rad=None, velocity_rad_s=velocity, effort_nm=effort)
    np.testing.assert_allclose(motor_law(damping_command, robot).torque(q, qd, big),
                               robot.kd * (velocity - qd) + effort)
    np.testing.assert_allclose(motor_law(None, robot).torque(q, qd, big), -robot.damping_kd * qd)
    limited = motor_law(command, robot).torque(q, qd, robot.torque_limit_nm * 0 + 0.5)
    assert np.all(np.abs(limited) <= 0.5)


def test_watchdog_times_out_into_latched_damping(robot):
    watchdog = CommandWatchdog(timeout_s=0.1)
    assert watchdog.active(0.0) is None and watchdog.in_damping  # nothing received yet
    command = JointCommand.hold(robot)
    watchdog.accept(command, now_s=1.0)
    assert watchdog.active(1.05) is command
    assert watchdog.active(1.1) is command  # exactly the timeout still holds
    assert watchdog.active(1.1001) is None and watchdog.counters.timeouts == 1
    assert watchdog.active(1.0) is None  # latched, even if the clock were read out of order
    assert watchdog.counters.timeouts == 1
    watchdog.accept(command, now_s=2.0)
    assert watchdog.active(2.01) is command and not watchdog.in_damping
    with pytest.raises(ValueError):
        CommandWatchdog(timeout_s=0.0)
