"""Heading hold at rest (ascento_policy.heading_hold): the actor sees its yaw drift as training
showed it (a world-fixed goal heading while told to hold), not the joystick's constant 0."""
import numpy as np
import pytest

from ascento_core.math3d import quat_from_yaw
from ascento_core.observation import ACTOR_TERMS, term_slices
from ascento_core.robot import load_robot
from ascento_policy.controller import PolicyController
from ascento_policy.heading_hold import HeadingHold
from ascento_policy.model import load_actor
from ascento_policy.observation import ImuSample, JointSample, TeleopCommand
from ascento_policy.safety import State
from ascento_policy.settings import PolicySettings, SafetySettings

REST = TeleopCommand()
HEADING = term_slices()["heading_error"]
HEADING_SCALE = next(t.scale for t in ACTOR_TERMS if t.name == "heading_error")


def test_at_rest_the_yaw_of_the_first_tick_is_held_and_its_error_fed():
    hold = HeadingHold()
    assert hold.resolve(REST, lambda: 0.3).heading_error_rad == 0.0
    assert hold.resolve(REST, lambda: 0.5).heading_error_rad == pytest.approx(-0.2)
    assert hold.resolve(REST, lambda: 0.1).heading_error_rad == pytest.approx(0.2)
    assert hold.counters.latched == 1
    # Across +-pi the error is the short way round.
    hold = HeadingHold()
    hold.resolve(REST, lambda: 3.1)
    assert hold.resolve(REST, lambda: -3.1).heading_error_rad == pytest.approx(6.2 - 2 * np.pi)


def test_a_command_passes_through_and_releases_the_held_yaw():
    hold = HeadingHold()
    hold.resolve(REST, lambda: 0.3)
    turn = TeleopCommand(heading_error_rad=0.4)
    assert hold.resolve(turn, lambda: 1.0) is turn and hold.held_yaw_rad is None
    drive = TeleopCommand(goal_xy_m=np.array([0.5, 0.0]))
    assert hold.resolve(drive, lambda: 1.0).heading_error_rad == 0.0
    # Back at rest: the yaw it came to rest at is held, not the first one.
    assert hold.resolve(REST, lambda: 1.2).heading_error_rad == 0.0
    assert hold.resolve(REST, lambda: 1.0).heading_error_rad == pytest.approx(0.2)
    assert hold.counters.latched == 2


def test_without_a_yaw_or_when_off_the_command_passes_through_and_is_counted():
    hold = HeadingHold()
    hold.resolve(REST, lambda: 0.3)
    assert hold.resolve(REST, lambda: None).heading_error_rad == 0.0
    assert hold.counters.no_yaw == 1 and hold.held_yaw_rad is None
    off = HeadingHold(enabled=False)
    assert off.resolve(REST, lambda: 0.3) is REST and off.resolve(REST, lambda: 0.9) is REST
    assert off.counters.latched == 0


def _controller(actor_path, heading_hold=True):
    settings = PolicySettings(heading_hold=heading_hold,
                              safety=SafetySettings(stand_up_time_s=0.04))
    return PolicyController(load_actor(actor_path, load_robot()), load_robot(), settings)


def _samples(t, yaw_rad):
    quat = quat_from_yaw(np.array(yaw_rad))
    return (ImuSample(t, quat, np.zeros(3), np.array([0, 0, 9.81])),
            JointSample(t, load_robot().default_position_rad.copy(), np.zeros(6)))


def test_the_running_policy_sees_its_yaw_drift_at_rest_and_not_before(torchscript_actor):
    c = _controller(torchscript_actor)
    t = 0.0
    c.tick(t, *_samples(t, 0.7), REST, t)
    c.safety.request_start(t)
    while c.safety.state != State.RUNNING:
        t = round(t + 0.02, 10)
        result = c.tick(t, *_samples(t, 0.7), REST, t)
        # Not running yet (stand-up): nothing held, the command's 0 goes in.
        assert result.observation[HEADING][0] == 0.0 and c.heading_hold.held_yaw_rad is None
    yaws = [0.7, 0.75, 0.85, 0.6]
    seen = []
    for yaw in yaws:
        t = round(t + 0.02, 10)
        seen.append(float(c.tick(t, *_samples(t, yaw), REST, t).observation[HEADING][0]))
    held = c.heading_hold.held_yaw_rad
    assert held == pytest.approx(0.7)
    np.testing.assert_allclose(seen, [HEADING_SCALE * (held - y) for y in yaws], atol=1e-6)
    c.safety.request_stop(t)
    t = round(t + 0.02, 10)
    c.tick(t, *_samples(t, 0.6), REST, t)
    assert c.heading_hold.held_yaw_rad is None


def test_heading_hold_false_keeps_the_command_s_zero(torchscript_actor):
    c = _controller(torchscript_actor, heading_hold=False)
    t = 0.0
    c.tick(t, *_samples(t, 0.0), REST, t)
    c.safety.request_start(t)
    for k in range(10):
        t = round(t + 0.02, 10)
        result = c.tick(t, *_samples(t, 0.1 * k), REST, t)
    assert c.safety.state == State.RUNNING and result.observation[HEADING][0] == 0.0


def test_the_float_yaw_equals_the_training_definition_and_moving_commands_read_no_yaw():
    from ascento_core.math3d import quat_from_axis_angle, quat_multiply, yaw_from_quat
    from ascento_policy.observation import yaw_single

    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        assert yaw_single(q) == pytest.approx(float(yaw_from_quat(q)), abs=1e-12)
    tilted = quat_multiply(quat_from_yaw(np.array(0.4)),
                           quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), np.array(0.3)))
    assert yaw_single(tilted) == pytest.approx(0.4)

    def no_yaw_needed():
        raise AssertionError("a moving command must not read the yaw")

    hold = HeadingHold()
    turn = TeleopCommand(heading_error_rad=0.2)
    assert hold.resolve(turn, no_yaw_needed) is turn
    assert hold.resolve(REST, lambda: 0.5).heading_error_rad == 0.0 and hold.held_yaw_rad == 0.5



def test_at_rest_the_tick_computes_the_base_orientation_once_and_builds_what_it_would_alone(
        torchscript_actor):
    from ascento_policy.settings import ImuSettings

    # A rotated mount, so that a reused orientation that differed from the builder's own would
    # change the observation (with the identity mount it is the IMU's quaternion either way).
    mount = [float(np.cos(0.15)), 0.0, float(np.sin(0.15)), 0.0]
    settings = PolicySettings(safety=SafetySettings(stand_up_time_s=0.04),
                              imu=ImuSettings(mounting_rotation_wxyz=mount))
    reusing, alone = (PolicyController(load_actor(torchscript_actor, load_robot()), load_robot(),
                                       settings) for _ in range(2))
    calls = {id(reusing): 0, id(alone): 0}

    def count_orientations(controller):
        original = controller.builder.base_orientation

        def counted(imu):
            calls[id(controller)] += 1
            return original(imu)
        controller.builder.base_orientation = counted

    for controller in (reusing, alone):
        count_orientations(controller)
    original_build = alone.builder.build
    alone.builder.build = lambda *args, orientation=None: original_build(*args[:5])

    t = 0.0
    for controller in (reusing, alone):
        controller.tick(t, *_samples(t, 0.3), REST, t)
        controller.safety.request_start(t)
    while reusing.safety.state != State.RUNNING:
        t = round(t + 0.02, 10)
        for controller in (reusing, alone):
            controller.tick(t, *_samples(t, 0.3), REST, t)
    for yaw in (0.3, 0.35, 0.5, 0.2):
        t = round(t + 0.02, 10)
        calls.update({k: 0 for k in calls})
        observations = [c.tick(t, *_samples(t, yaw), REST, t).observation
                        for c in (reusing, alone)]
        assert calls == {id(reusing): 1, id(alone): 2}
        np.testing.assert_array_equal(observations[0], observations[1])
    assert reusing.heading_hold.held_yaw_rad is not None and observations[0][HEADING][0] != 0.0
