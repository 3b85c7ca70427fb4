"""The simulated robot without ROS (ascento_sim_bridge.sim_core): motors, IMU, timeout, seed."""
import dataclasses

import numpy as np
import pytest

from ascento_core.config import ConfigError
from ascento_core.joint_command import CommandRejected, JointCommand, motor_law
from ascento_core.math3d import projected_gravity, quat_rotate_inverse
from ascento_sim_bridge.config import load_sim_config, parse_overrides
from ascento_sim_bridge.sim_core import SimRobot


def make_sim(**overrides) -> SimRobot:
    flat = [f"{k}={v}" for k, v in overrides.items()]
    return SimRobot(load_sim_config(overrides=parse_overrides(flat)))


def run(sim: SimRobot, seconds: float, command: JointCommand | None = None):
    samples = []
    for _ in range(int(round(seconds * sim.config.control_rate_hz))):
        if command is not None:
            sim.submit_command(command)
        samples.extend(sim.step_period())
    return samples


def test_pd_holds_the_home_pose_with_the_base_fixed():
    sim = make_sim(fixed_base=True)
    home = sim.robot.default_position_rad
    samples = run(sim, 2.0, JointCommand.hold(sim.robot))
    last = samples[-1]
    legs = sim.robot.is_position_joint
    assert np.max(np.abs(last.joint_position_rad[legs] - home[legs])) < 0.03
    assert np.max(np.abs(last.joint_velocity_rad_s)) < 1e-2
    assert not sim.in_damping
    # The same legs without PD (damping only) sag far away from home: the check can fail.
    limp = make_sim(fixed_base=True)
    sagged = run(limp, 2.0)[-1]
    assert np.max(np.abs(sagged.joint_position_rad[legs] - home[legs])) > 0.08


def test_wheels_track_a_commanded_velocity():
    sim = make_sim(fixed_base=True, **{"spawn.clearance_m": 0.05})  # wheels spin in the air
    target = np.array([0, 0, 0, 0, 6.0, -4.0])
    samples = run(sim, 1.0, JointCommand.hold(sim.robot, velocity_rad_s=target))
    wheel_speed = samples[-1].joint_velocity_rad_s[4:]
    np.testing.assert_allclose(wheel_speed, target[4:], rtol=0.05)
    # Wheel angles are unwrapped: 1 s at ~6 rad/s is well past 2 pi.
    assert samples[-1].joint_position_rad[4] > 4.0


def test_target_speeds_above_the_motor_limit_are_clamped_and_counted():
    sim = make_sim(fixed_base=True)
    names = list(sim.robot.joint_names)
    command = sim.submit(names, [], [0, 0, 0, 0, 1000.0, 0], [])
    assert command.velocity_rad_s[4] == sim.robot.speed_limit_rad_s[4]
    assert sim.counters.clamped_velocity == 1


@pytest.mark.parametrize("pitch, roll", [(0.3, 0.0), (0.0, -0.25), (0.4, 0.2)])
def test_imu_gravity_is_right_when_the_base_is_tilted(pitch, roll):
    sim = make_sim(fixed_base=True, **{"spawn.pitch_rad": pitch, "spawn.roll_rad": roll})
    sample = run(sim, 0.2, JointCommand.hold(sim.robot))[-1]
    # Expected gravity direction in the base frame for this tilt, written independently:
    # R = Ry(pitch) Rx(roll); g_base = R^T (0, 0, -1).
    cp, sp, cr, sr = np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    expected = np.array([sp, -cp * sr, -cp * cr])
    np.testing.assert_allclose(projected_gravity(sample.orientation_wxyz), expected, atol=1e-6)
    # The accelerometer measures specific force: minus gravity, +9.81 along "up".
    np.testing.assert_allclose(sample.linear_acceleration_m_s2, -9.81 * expected, atol=0.02)
    np.testing.assert_allclose(sample.angular_velocity_rad_s, np.zeros(3), atol=1e-6)


def test_level_still_imu_reads_plus_g_on_z():
    sim = make_sim(fixed_base=True)
    sample = run(sim, 0.1, JointCommand.hold(sim.robot))[-1]
    np.testing.assert_allclose(sample.linear_acceleration_m_s2, [0, 0, 9.81], atol=0.02)
    np.testing.assert_allclose(sample.orientation_wxyz, [1, 0, 0, 0], atol=1e-9)


def test_command_timeout_leads_to_damping():
    sim = make_sim(fixed_base=True)
    command = JointCommand.hold(sim.robot, velocity_rad_s=[0, 0, 0, 0, 5.0, 5.0])
    run(sim, 0.5, command)
    assert not sim.in_damping and sim.counters.timeouts == 0
    run(sim, 0.08)  # below the 0.1 s timeout: still the last command
    assert not sim.in_damping
    samples = run(sim, 0.3)  # past it: damping, latched
    assert sim.in_damping and sim.counters.timeouts == 1
    last = samples[-1]
    expected = motor_law(None, sim.robot).torque(last.joint_position_rad, last.joint_velocity_rad_s,
                                                 sim.robot.torque_limit_nm)
    np.testing.assert_allclose(last.joint_effort_nm, expected, atol=1e-9)
    assert abs(last.joint_velocity_rad_s[4]) < 1.0  # the wheels were braked from 5 rad/s
    sim.submit_command(command)
    run(sim, 0.02)
    assert not sim.in_damping


def test_bad_commands_are_rejected_counted_and_the_motors_stay_safe():
    sim = make_sim(fixed_base=True)
    names = list(sim.robot.joint_names)
    bad = [
        (names, [float("nan")] * 6, [], [], "non_finite"),
        (names, [0.0] * 4, [], [], "bad_length"),
        (names[:5] + ["flux_capacitor"], [], [], [], "unknown_joint"),
    ]
    for command_names, position, velocity, effort, reason in bad:
        with pytest.raises(CommandRejected) as caught:
            sim.submit(command_names, position, velocity, effort)
        assert caught.value.reason == reason
    assert sim.counters.rejected == {"non_finite": 1, "bad_length": 1, "unknown_joint": 1,
                                     "duplicate_joint": 0, "missing_joint": 0}
    assert sim.counters.accepted == 0
    last = run(sim, 0.1)[-1]
    assert sim.in_damping
    expected = -sim.robot.damping_kd * last.joint_velocity_rad_s
    np.testing.assert_allclose(last.joint_effort_nm, expected, atol=1e-9)


def test_empty_position_is_the_damping_command_kp_dropped():
    sim = make_sim(fixed_base=True)
    names = list(sim.robot.joint_names)
    sim.submit(names, [], [0, 0, 0, 0, 2.0, 2.0], [0.5, 0, 0, 0, 0, 0])
    last = run(sim, 0.1)[-1]
    kd = sim.robot.kd
    expected = np.clip(kd * (np.array([0, 0, 0, 0, 2.0, 2.0]) - last.joint_velocity_rad_s)
                       + np.array([0.5, 0, 0, 0, 0, 0]), -sim.robot.torque_limit_nm,
                       sim.robot.torque_limit_nm)
    np.testing.assert_allclose(last.joint_effort_nm, expected, atol=1e-9)


def test_actuator_latency_delays_the_torque_by_whole_physics_steps():
    fast, slow = make_sim(fixed_base=True), make_sim(fixed_base=True, actuator_latency_s=0.004)
    assert slow.latency_steps == 2
    command = JointCommand.hold(fast.robot, velocity_rad_s=[0, 0, 0, 0, 5.0, 5.0])
    wheel_torque = {}
    for name, sim in (("fast", fast), ("slow", slow)):
        sim.submit_command(command)
        torques = []
        for _ in range(4):
            sim._physics_step()
            torques.append(float(sim.data.actuator_force[4]))  # torque used in that step
        wheel_torque[name] = torques
    # kd * (5 - qd) ~ 5 Nm as soon as it applies; damping (~0 at rest) before.
    assert wheel_torque["fast"][0] > 4.0
    assert max(abs(t) for t in wheel_torque["slow"][:2]) < 0.5
    assert wheel_torque["slow"][2] > 4.0
    with pytest.raises(ConfigError, match="actuator_latency_s"):
        make_sim(actuator_latency_s=0.003)


def _trajectory(seed: int, seconds: float = 1.5):
    sim = make_sim(seed=seed, **{"pushes.enabled": True, "pushes.interval_min_s": 0.2,
                                 "pushes.interval_max_s": 0.4,
                                 "imu.gyro_noise_std_rad_s": 0.01,
                                 "imu.accel_bias_random_std_m_s2": 0.05})
    command = JointCommand.hold(sim.robot, velocity_rad_s=[0, 0, 0, 0, 2.0, 2.0])
    samples = run(sim, seconds, command)
    assert sim.pushes >= 2
    return np.array([np.concatenate([s.joint_position_rad, s.angular_velocity_rad_s,
                                     s.linear_acceleration_m_s2]) for s in samples])


def test_same_seed_same_trajectory_other_seed_other_trajectory():
    first, again, other = _trajectory(5), _trajectory(5), _trajectory(6)
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first, other)


def test_reset_restarts_the_episode_at_the_spawn_pose_in_damping():
    sim = make_sim(**{"spawn.x_m": 1.0, "spawn.yaw_rad": 0.5})
    start = sim.ground_truth()
    run(sim, 0.5, JointCommand.hold(sim.robot, velocity_rad_s=[0, 0, 0, 0, 8.0, 8.0]))
    moved = sim.ground_truth()
    assert np.linalg.norm(moved.position_m - start.position_m) > 0.05
    time_before = sim.time_s
    sim.reset()
    sim.sample()
    again = sim.ground_truth()
    np.testing.assert_allclose(again.position_m, start.position_m)
    np.testing.assert_allclose(again.orientation_wxyz, start.orientation_wxyz)
    assert sim.in_damping and sim.episode == 2
    assert sim.time_s == time_before  # sim time stays monotonic across episodes
    # Wheels touch down at once: the spawn height follows the terrain.
    np.testing.assert_allclose(start.position_m[2], sim.robot.default_base_height_m + 0.002)


def test_ground_truth_twin_state_and_contacts():
    sim = make_sim(**{"spawn.clearance_m": 0.0})
    run(sim, 0.1, JointCommand.hold(sim.robot))
    truth = sim.ground_truth()
    forces = truth.wheel_contact_force_n
    mass = float(np.sum(sim.model.body_mass))
    # Early in the fall the wheels carry (about) the weight, pushing up.
    assert forces[2] > 0 and forces[5] > 0
    assert 0.5 * mass * 9.81 < forces[2] + forces[5] < 1.5 * mass * 9.81
    world_velocity = sim.data.qvel[0:3]
    np.testing.assert_allclose(quat_rotate_inverse(truth.orientation_wxyz, world_velocity),
                               truth.linear_velocity_m_s)


@pytest.mark.parametrize("override, key", [
    ({"sensor_rate_hz": 300.0}, "sensor_rate_hz"),
    ({"control_rate_hz": 60.0}, "control_rate_hz"),
    ({"terrain": {"kind": "lava"}}, "terrain"),
    ({"terrain": {"kind": "flat", "params": {"step_height_m": 0.1}}}, "terrain"),
])
def test_bad_derived_configuration_fails_naming_the_key(override, key):
    config = load_sim_config(overrides=override)
    with pytest.raises(ConfigError, match=key):
        SimRobot(config)


@pytest.mark.parametrize("assignment, key", [
    ("clock_mode=fast", "clock_mode"),
    ("imu.gyro_noise_std_rad_s=-1", "imu.gyro_noise_std_rad_s"),
    ("pushes.interval_max_s=0.5", "interval_max_s"),
    ("spawn.height_m=3", "spawn.height_m"),
    ("friction=0", "friction"),
    ("imu.gyro_bias_rad_s=[1, 2]", "imu.gyro_bias_rad_s"),
    ("lockstep_resend_after_s=1.5", "lockstep_resend_after_s"),
    ("cpu_latency_us=-2", "cpu_latency_us"),
])
def test_bad_configuration_fails_naming_the_key(assignment, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_sim_config(overrides=parse_overrides([assignment]))


def test_config_file_defaults_match_the_schema_defaults():
    from ascento_sim_bridge.config import SimConfig

    assert dataclasses.asdict(load_sim_config()) == dataclasses.asdict(SimConfig())


def test_the_spawn_holds_the_base_until_an_active_command_then_releases_it():
    from ascento_core.math3d import projected_gravity as gravity_of

    def tilt(sim):
        return float(np.arccos(np.clip(-gravity_of(sim.ground_truth().orientation_wxyz)[2], -1, 1)))

    sim = make_sim()
    assert sim.base_held
    spawn = sim.ground_truth().position_m.copy()
    run(sim, 2.0)  # damping: the legs go limp, the base stays where a person holds it
    assert sim.base_held and tilt(sim) < 1e-6
    np.testing.assert_allclose(sim.ground_truth().position_m, spawn, atol=1e-9)
    run(sim, 0.1, JointCommand.hold(sim.robot))
    assert not sim.base_held and sim.status()["base_held"] is False
    sim.reset()
    assert sim.base_held  # every respawn is held again
    # Without the hold a robot in damping falls over (what a start request used to meet).
    free = make_sim(**{"spawn.hold_until_active_command": False})
    run(free, 2.0)
    assert not free.base_held and tilt(free) > 1.0
