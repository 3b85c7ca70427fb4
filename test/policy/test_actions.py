"""Action decoding through the contract's scales/offsets, clipping and clamping with counters."""
import numpy as np

from ascento_core.robot import load_robot
from ascento_policy.actions import ActionDecoder
from policy_actors import robot_contract


def decoder(**kwargs):
    return ActionDecoder(robot_contract(**kwargs), load_robot())


def test_decodes_position_and_velocity_targets():
    d = decoder()
    targets = d.decode(d.clip(np.array([0.2, -0.4, 0.0, 1.0, 0.5, -1.0])))
    np.testing.assert_allclose(targets.position_rad, [-0.6 + 0.1, 1.2 - 0.2, -0.6, 1.2 + 0.5, 0, 0])
    np.testing.assert_allclose(targets.velocity_rad_s, [0, 0, 0, 0, 5.0, -10.0])
    assert d.counters.clamped_position == d.counters.clamped_velocity == 0


def test_clips_the_raw_action_to_action_clip_and_counts():
    d = decoder()
    clipped = d.clip(np.array([9.0, -9.0, 0.0, 0.0, 0.0, 5.0]))
    np.testing.assert_allclose(clipped, [5.0, -5.0, 0, 0, 0, 5.0])
    assert d.counters.action_clipped == 2


def test_clamps_positions_to_joint_limits_and_speeds_to_motor_limits():
    d = decoder()
    # left_hip: -0.6 + 0.5*5 = 1.9 > 0.8; left_knee: 1.2 - 2.5 = -1.3 < 0; wheels 10*5 = 50 > 30.
    targets = d.decode(np.array([5.0, -5.0, 0.0, 0.0, 5.0, -4.0]))
    np.testing.assert_allclose(targets.position_rad, [0.8, 0.0, -0.6, 1.2, 0, 0])
    np.testing.assert_allclose(targets.velocity_rad_s, [0, 0, 0, 0, 30.0, -30.0])
    assert d.counters.clamped_position == 2 and d.counters.clamped_velocity == 2
    assert d.counters.per_joint == {"left_hip": 1, "left_knee": 1, "right_hip": 0,
                                    "right_knee": 0, "left_wheel": 1, "right_wheel": 1}


def test_soft_start_blends_from_the_measured_pose():
    d = decoder()
    measured = np.array([0.0, 0.4, -1.0, 2.0, 123.0, -5.0])
    start = d.default_targets(measured, 0.0)
    np.testing.assert_allclose(start.position_rad, [0.0, 0.4, -1.0, 2.0, 0, 0])
    half = d.default_targets(measured, 0.5)
    np.testing.assert_allclose(half.position_rad, [-0.3, 0.8, -0.8, 1.6, 0, 0])
    end = d.default_targets(measured, 1.0)
    np.testing.assert_allclose(end.position_rad, [-0.6, 1.2, -0.6, 1.2, 0, 0])
    np.testing.assert_allclose(end.velocity_rad_s, np.zeros(6))
