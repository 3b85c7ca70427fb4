"""Golden observation tests, term by term: known samples -> known vector (paper order, scales)."""
import dataclasses

import numpy as np
import pytest

from ascento_core.math3d import quat_from_axis_angle, quat_multiply
from ascento_core.observation import ACTOR_TERMS, term_slices
from ascento_core.robot import load_robot
from ascento_policy.observation import (ImuSample, JointSample, ObservationBuilder,
                                        ObservationError, TeleopCommand, tilt_rad)
from policy_actors import robot_contract

S = term_slices()
DEFAULT = np.array([-0.6, 1.2, -0.6, 1.2, 0.0, 0.0])
YAW_90 = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.array(np.pi / 2))
PITCH = 0.3
PITCHED = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), np.array(PITCH))


def builder(contract=None, **kwargs):
    return ObservationBuilder(contract or robot_contract(), default_height_m=0.463, **kwargs)


def imu(orientation=(1.0, 0, 0, 0), gyro=(0.0, 0, 0), accel=(0.0, 0, 9.81), stamp=1.0):
    return ImuSample(stamp, None if orientation is None else np.asarray(orientation, float),
                     np.asarray(gyro, float), np.asarray(accel, float))


def joints(offset=(0.0,) * 6, stamp=1.0, velocity=(0.0,) * 6):
    return JointSample(stamp, DEFAULT + np.asarray(offset), np.asarray(velocity, float))


def build(b, imu_sample=None, joint_sample=None, teleop=None, last_action=np.zeros(6)):
    return b.build(imu_sample or imu(), joint_sample or joints(), teleop or TeleopCommand(),
                   last_action, 0.02)


def test_upright_still_robot_at_default_pose_is_the_known_vector():
    obs = build(builder())
    expected = np.zeros(27, np.float32)
    expected[S["projected_gravity"]] = [0, 0, -1]
    expected[S["height_command"]] = 0.463  # no teleop yet: default base height of the model
    assert obs.dtype == np.float32 and obs.shape == (27,)
    np.testing.assert_allclose(obs, expected, atol=1e-7)


def test_angular_velocity_is_scaled_by_the_contract():
    obs = build(builder(), imu(gyro=(0.4, -0.8, 1.2)))
    np.testing.assert_allclose(obs[S["base_angular_velocity"]], [0.1, -0.2, 0.3], atol=1e-7)


def test_projected_gravity_of_a_pitched_base():
    obs = build(builder(), imu(orientation=PITCHED))
    np.testing.assert_allclose(obs[S["projected_gravity"]],
                               [np.sin(PITCH), 0.0, -np.cos(PITCH)], atol=1e-6)


def test_imu_mounting_rotation_applies_to_gyro_and_orientation():
    """IMU yawed 90 deg on the base: its x axis is the base's y axis."""
    b = builder(imu_mounting_wxyz=YAW_90)
    # The base rolls at 1 rad/s about its x axis = about the IMU's -y axis; base pitched 0.3 rad.
    orientation_imu = quat_multiply(PITCHED, YAW_90)  # world->imu = world->base * base->imu
    obs = build(b, imu(orientation=orientation_imu, gyro=(0.0, -1.0, 0.0)))
    np.testing.assert_allclose(obs[S["base_angular_velocity"]], [0.25, 0.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(obs[S["projected_gravity"]],
                               [np.sin(PITCH), 0.0, -np.cos(PITCH)], atol=1e-6)


def test_orientation_fallback_uses_the_accelerometer_through_the_mounting():
    b = builder(imu_mounting_wxyz=YAW_90)
    g = 9.81
    # Still base pitched 0.3 rad: specific force in base (-g sin, 0, g cos); in the IMU (0, g sin, g cos).
    obs = build(b, imu(orientation=None, accel=(0.0, g * np.sin(PITCH), g * np.cos(PITCH))))
    np.testing.assert_allclose(obs[S["projected_gravity"]],
                               [np.sin(PITCH), 0.0, -np.cos(PITCH)], atol=1e-6)
    assert b.counters.orientation_fallback_used == 1
    with pytest.raises(ObservationError, match="no orientation"):
        build(builder(orientation_fallback="refuse"), imu(orientation=None))


def test_joint_positions_are_articulated_joints_minus_default_pose():
    obs = build(builder(), joint_sample=joints((0.1, -0.2, 0.3, -0.4, 12.0, -7.0)))
    np.testing.assert_allclose(obs[S["joint_positions"]], [0.1, -0.2, 0.3, -0.4], atol=1e-6)


def test_joint_velocities_are_the_position_change_over_the_last_period():
    b = builder()
    first = build(b, joint_sample=joints(stamp=1.00, velocity=(9.0,) * 6))
    np.testing.assert_allclose(first[S["joint_velocities"]], np.zeros(6))  # no earlier sample
    assert b.counters.velocity_first_sample == 1
    delta = np.array([0.02, -0.04, 0.01, 0.0, 0.2, -0.3])  # over 20 ms
    second = build(b, joint_sample=joints(delta, stamp=1.02, velocity=(9.0,) * 6))
    np.testing.assert_allclose(second[S["joint_velocities"]],
                               0.05 * np.array([1.0, -2.0, 0.5, 0.0, 10.0, -15.0]), rtol=1e-5)
    # A skipped tick: the difference spans 40 ms and is divided by it.
    third = build(b, joint_sample=joints(delta + 0.04, stamp=1.06))
    np.testing.assert_allclose(third[S["joint_velocities"]], 0.05 * np.ones(6), rtol=1e-5)


def test_measured_joint_velocities_when_configured():
    b = builder(joint_velocity_source="measured")
    measured = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    obs = build(b, joint_sample=joints(velocity=measured))
    np.testing.assert_allclose(obs[S["joint_velocities"]], 0.05 * measured, rtol=1e-6)


def test_teleop_terms_clip_and_clamp_with_counters():
    b = builder()
    teleop = TeleopCommand(goal_xy_m=np.array([3.0, 4.0]), heading_error_rad=0.5,
                           height_command_m=0.6, stair_mode=True)
    obs = build(b, teleop=teleop)
    np.testing.assert_allclose(obs[S["goal_direction"]], [0.6, 0.8], atol=1e-6)
    np.testing.assert_allclose(obs[S["heading_error"]], [0.5])
    np.testing.assert_allclose(obs[S["height_command"]], [0.5])  # contract range [0.30, 0.50]
    np.testing.assert_allclose(obs[S["stair_mode"]], [1.0])
    assert b.counters.goal_direction_clipped == 1 and b.counters.height_command_clamped == 1


def test_last_action_from_memory():
    action = np.array([0.5, -1.0, 1.5, -2.0, 2.5, -3.0])
    obs = build(builder(), last_action=action)
    np.testing.assert_allclose(obs[S["last_action"]], action)


def test_whole_vector_golden():
    b = builder()
    build(b, joint_sample=joints(stamp=0.98))
    obs = build(b, imu(orientation=PITCHED, gyro=(0.4, 0.0, -0.4)),
                joints((0.1, 0.0, 0.0, -0.1, 0.2, 0.4), stamp=1.0),
                TeleopCommand(np.array([0.5, 0.0]), -0.25, 0.4, False),
                np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
    expected = [0.1, 0.0, -0.1, np.sin(PITCH), 0.0, -np.cos(PITCH), 0.5, 0.0, -0.25, 0.4, 0.0,
                0.1, 0.0, 0.0, -0.1, 0.25, 0.0, 0.0, -0.25, 0.5, 1.0,
                0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    np.testing.assert_allclose(obs, np.array(expected, np.float32), atol=1e-6)


def test_the_contract_drives_terms_order_and_scales():
    terms = [dataclasses.replace(t, scale=0.5) if t.name == "base_angular_velocity" else t
             for t in ACTOR_TERMS if t.name != "stair_mode"]
    terms = [terms[-1]] + terms[:-1]  # last_action first
    contract = robot_contract(terms=terms)
    obs = build(builder(contract), imu(gyro=(1.0, 2.0, 3.0)),
                last_action=np.full(6, 0.7))
    assert obs.shape == (26,)
    np.testing.assert_allclose(obs[:6], 0.7, rtol=1e-6)
    np.testing.assert_allclose(obs[6:9], [0.5, 1.0, 1.5])


@pytest.mark.parametrize("where", ["gyro", "accel", "orientation", "position", "last_action"])
def test_non_finite_inputs_raise(where):
    bad = dict(gyro=(0.0, np.nan, 0.0)) if where == "gyro" else {}
    imu_sample = imu(**bad) if where == "gyro" else imu(accel=(np.inf, 0, 9.81)) \
        if where == "accel" else imu(orientation=(np.nan, 0, 0, 0)) if where == "orientation" \
        else imu()
    joint_sample = joints((np.nan, 0, 0, 0, 0, 0)) if where == "position" else joints()
    last = np.array([0, 0, np.inf, 0, 0, 0.0]) if where == "last_action" else np.zeros(6)
    with pytest.raises(ObservationError, match="not finite"):
        build(builder(), imu_sample, joint_sample, last_action=last)


def test_tilt_from_projected_gravity():
    assert tilt_rad(np.array([0.0, 0.0, -1.0])) == pytest.approx(0.0)
    assert tilt_rad(np.array([np.sin(PITCH), 0.0, -np.cos(PITCH)])) == pytest.approx(PITCH)
    assert tilt_rad(np.array([0.0, 0.0, 1.0])) == pytest.approx(np.pi)


def test_robot_default_pose_matches_the_contract_used_here():
    assert np.allclose(load_robot().default_position_rad, DEFAULT)


@pytest.mark.parametrize("options", [
    {}, {"imu_mounting_wxyz": tuple(quat_multiply(YAW_90, PITCHED))},
    {"joint_velocity_source": "measured"}])
def test_fast_build_equals_the_training_functions_on_random_inputs(options):
    """``build`` fills the vector by hand; ``reference_build`` goes through the training code's
    ``raw_terms`` + ``assemble``. They must agree on any input, with any contract order."""
    rng = np.random.default_rng(3)
    terms = list(ACTOR_TERMS)
    rng.shuffle(terms)
    for contract in (robot_contract(), robot_contract(terms=terms)):
        b = builder(contract, **options)
        for k in range(200):
            q = rng.normal(size=4)
            sample = imu(q / np.linalg.norm(q) if k % 5 else None, rng.normal(size=3),
                         rng.normal(size=3) + [0, 0, 9.81], stamp=1.0 + 0.02 * k)
            js = joints(rng.normal(size=6) * 0.3, stamp=1.0 + 0.02 * k,
                        velocity=rng.normal(size=6))
            teleop = TeleopCommand(rng.normal(size=2), float(rng.normal()),
                                   float(rng.uniform(0.2, 0.6)), bool(k % 2))
            action = rng.normal(size=6)
            expected = b.reference_build(sample, js, teleop, action, 0.02)
            np.testing.assert_allclose(build(b, sample, js, teleop, action), expected,
                                       rtol=0, atol=1e-6)


def test_a_fast_path_that_differs_from_training_refuses_to_construct(monkeypatch):
    import ascento_policy.observation as observation

    # gravity pointing up: wrong for every orientation but one
    monkeypatch.setattr(observation, "projected_gravity_single", lambda q: np.array([0, 0, 1.0]))
    with pytest.raises(AssertionError, match="differs from the training definition"):
        builder()


def test_yaw_rate_is_the_angular_velocity_about_up():
    import math

    from ascento_policy.observation import yaw_rate_rad_s

    assert yaw_rate_rad_s(np.array([0.0, 0.0, -1.0]), np.array([0.3, -0.2, 2.0])) == 2.0
    # Pitched by 30 deg (nose down): up is (-sin, 0, cos) in the body... gravity = (sin, 0, -cos).
    a = math.radians(30)
    gravity = np.array([math.sin(a), 0.0, -math.cos(a)])
    omega = -gravity * 5.0  # a pure turn about world up at 5 rad/s, seen in the body frame
    assert yaw_rate_rad_s(gravity * 9.81, omega) == pytest.approx(5.0)
