"""Each reward term against hand-computed values (paper Table "Rewards" and shaping)."""
import numpy as np
import pytest

from ascento_train import rewards as R

DT = 0.02


def test_position_reward_only_in_the_last_window():
    d = np.array([0.0, 1.0, 2.0, 0.0])
    t = np.array([4.5, 4.5, 5.0, 3.9])  # T = 6, T_r = 2: active for t > 4
    got = R.position(d, t, 6.0, 2.0, 10.0, DT)
    expected = [10 * DT / 2 * 1.0, 10 * DT / 2 * 0.5, 10 * DT / 2 * 0.2, 0.0]
    np.testing.assert_allclose(got, expected)
    # At the goal for the whole window the episode sum is the coefficient.
    steps = int(2.0 / DT)
    assert steps * R.position(np.zeros(1), np.full(1, 5.0), 6.0, 2.0, 10.0, DT)[0] == pytest.approx(10.0)


def test_position_precise_kernel_and_window():
    d = np.array([0.0, 0.25, 0.5, 0.0])
    t = np.array([4.5, 4.5, 5.0, 3.9])
    got = R.position_precise(d, t, 6.0, 2.0, 0.25, 10.0, DT)
    expected = [10 * DT / 2, 10 * DT / 2 * np.exp(-1.0), 10 * DT / 2 * np.exp(-4.0), 0.0]
    np.testing.assert_allclose(got, expected)
    steps = int(2.0 / DT)
    assert steps * R.position_precise(np.zeros(1), np.full(1, 5.0), 6.0, 2.0, 0.25, 10.0, DT)[0] \
        == pytest.approx(10.0)


def test_pos_bias_is_the_cosine():
    v = np.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, 0.0]])
    to_goal = np.array([[3.0, 0.0], [1.0, 1.0], [1.0, 0.0], [1.0, 0.0]])
    got = R.pos_bias(v, to_goal, 1.0, DT)
    np.testing.assert_allclose(got, [DT, DT * np.sqrt(0.5), -DT, 0.0])


def test_stall_penalty():
    speed = np.array([0.05, 0.05, 0.2, 0.05])
    dist = np.array([1.0, 0.4, 1.0, 0.51])
    np.testing.assert_allclose(R.stall(speed, dist, 0.1, 0.5, 1.0, DT), [-DT, 0, 0, -DT])


def test_face_goal():
    err = np.array([0.5, -1.0, 2.0])
    dist = np.array([1.0, 2.0, 0.3])
    np.testing.assert_allclose(R.face_goal(err, dist, 0.5, 0.1, DT), [-0.05 * DT, -0.1 * DT, 0.0])


def test_shaping_terms():
    np.testing.assert_allclose(R.squared_norm(np.array([[1.0, 2.0]]), -0.5, DT), [-0.5 * 5 * DT])
    np.testing.assert_allclose(R.base_height(np.array([0.40]), np.array([0.45]), -20.0, DT),
                               [-20.0 * 0.0025 * DT])


def test_pos_bias_switches_off_at_half_the_best_and_stays_off():
    switch = R.PosBiasSwitch(best_episode_sum=10.0, fraction=0.5, window_episodes=4)
    switch.update(np.array([6.0, 6.0, 6.0]))  # not enough episodes yet
    assert switch.active
    switch.update(np.array([1.0]))  # mean 4.75 < 5
    assert switch.active and not switch.consume_switch_event()
    switch.update(np.array([6.0]))  # window [6, 6, 1, 6] -> 4.75; still on
    assert switch.active
    switch.update(np.array([9.0]))  # [6, 1, 6, 9] -> 5.5 >= 5
    assert not switch.active and switch.switched_off_now
    switch.update(np.array([0.0, 0.0, 0.0, 0.0]))
    assert not switch.active
    assert switch.consume_switch_event() and not switch.consume_switch_event()


def test_wheel_air_time_counts_a_lift_and_pays_it_at_touchdown():
    dt = 0.02
    air = np.zeros((1, 2))
    # left wheel: 10 steps in the air, then contact; right wheel: always on the ground
    paid = []
    for step in range(12):
        in_contact = np.array([[step == 0 or step >= 11, True]])
        touchdown, landed_after, air = R.update_air_time(air, in_contact, dt)
        paid.append(R.wheel_air_time(landed_after, touchdown, 0.1, np.array([True]), 50.0, dt)[0])
        if step == 11:
            assert touchdown.tolist() == [[True, False]]
            assert landed_after[0, 0] == pytest.approx(10 * dt)
    assert paid[:11] == [0.0] * 11
    assert paid[11] == pytest.approx(50.0 * dt * (10 * dt - 0.1))  # 0.2 s lift: +0.1 s over
    assert air.tolist() == [[0.0, 0.0]]


def test_wheel_air_time_bounce_costs_and_inactive_envs_get_nothing():
    landed = np.array([[0.04, 0.0], [0.3, 0.3]])
    touchdown = np.array([[True, False], [True, True]])
    out = R.wheel_air_time(landed, touchdown, 0.1, np.array([True, False]), 50.0, 0.02)
    np.testing.assert_allclose(out, [50.0 * 0.02 * (0.04 - 0.1), 0.0])


def test_env_pays_wheel_air_time_on_stairs_tiles_only():
    from ascento_train.env import AscentoStairEnv
    from conftest import small_config

    env = AscentoStairEnv(small_config(rewards={"wheel_air_time": 50.0},
                                       ppo={"num_envs": 8}))
    import torch
    for _ in range(60):
        env.step(torch.zeros(env.num_envs, 6))
    on_stairs = env.tiles.stairs[env.tile_ids]
    assert "wheel_air_time" in env.episode_sums
    assert (env.episode_sums["wheel_air_time"][~on_stairs] == 0.0).all()


def test_env_pays_position_precise_only_when_configured_and_in_the_window():
    from ascento_train.env import AscentoStairEnv
    from conftest import small_config
    import torch

    off = AscentoStairEnv(small_config(ppo={"num_envs": 4}))
    off.step(torch.zeros(off.num_envs, 6))
    assert "position_precise" not in off.episode_sums
    env = AscentoStairEnv(small_config(rewards={"position_precise": 10.0},
                                       ppo={"num_envs": 4}))
    for _ in range(10):  # 0.2 s: far before the last 2 s of the episode
        env.step(torch.zeros(env.num_envs, 6))
    assert (env.episode_sums["position_precise"] == 0.0).all()


def test_heading_near_goal_only_within_the_near_goal_distance():
    error = np.array([0.5, -0.5, 1.0, 0.0])
    distance = np.array([0.2, 0.5, 0.8, 0.1])
    got = R.heading_near_goal(error, distance, 0.5, 0.1, DT)
    np.testing.assert_allclose(got, [-0.1 * DT * 0.5, -0.1 * DT * 0.5, 0.0, 0.0])


def test_yaw_rate_penalty_makes_spinning_cost_more_than_the_position_reward_earns():
    # The actors up to v9 spun at ~14 rad/s, the first fine-tune still at ~2 rad/s; at
    # train.yaml's coefficient a whole 6 s episode at 2 rad/s costs more than a tenth of reward
    # #1's best episode sum (10), at 14 rad/s many times that sum, a half-second 2 rad/s turn
    # (90 deg) almost nothing.
    from ascento_train.config import load_train_config

    rewards = load_train_config().rewards
    coeff, free = rewards.yaw_rate, rewards.yaw_rate_free_rad_s
    assert coeff < 0
    steps = int(6.0 / DT)
    spin = steps * R.yaw_rate_beyond(np.array([14.0]), free, coeff, DT)[0]
    slow_spin = steps * R.yaw_rate_beyond(np.array([2.0]), free, coeff, DT)[0]
    turn = int(0.5 / DT) * R.yaw_rate_beyond(np.array([2.0]), free, coeff, DT)[0]
    assert spin < -50.0 and slow_spin < -1.0 and turn > -0.15


def test_a_positive_yaw_rate_coefficient_fails_naming_the_key():
    from ascento_core.config import ConfigError
    from ascento_train.config import load_train_config

    with pytest.raises(ConfigError, match="rewards.yaw_rate"):
        load_train_config(overrides={"rewards": {"yaw_rate": 0.01}})


def test_yaw_rate_beyond_the_free_band_by_hand():
    yaw_rate = np.array([0.0, 0.8, -1.0, 1.5, -3.0, 14.0])
    got = R.yaw_rate_beyond(yaw_rate, 1.0, -0.2, DT)
    np.testing.assert_allclose(got, [0.0, 0.0, 0.0, -0.2 * DT * 0.25, -0.2 * DT * 4.0,
                                     -0.2 * DT * 169.0])


def test_yaw_rate_with_no_free_band_is_the_squared_yaw_rate():
    yaw_rate = np.array([-2.0, 0.5, 14.0])
    np.testing.assert_allclose(R.yaw_rate_beyond(yaw_rate, 0.0, -0.05, DT),
                               R.squared_norm(yaw_rate[:, None], -0.05, DT))


def test_yaw_turn_free_overlay_lets_a_turn_go_free_and_still_makes_a_spin_cost():
    # 6 s at a mean 2 rad/s (the evaluation's "spinning" threshold) costs more than a tenth of
    # reward #1's best episode sum (10), v9's 14 rad/s many times it, a 90 deg turn at 1 rad/s
    # nothing.
    from ascento_core.paths import config_file
    from ascento_train.config import load_train_config

    rewards = load_train_config(overlays=[config_file("ascento_train", "yaw_turn_free.yaml")]).rewards
    cost = lambda w, s: int(s / DT) * R.yaw_rate_beyond(np.array([w]), rewards.yaw_rate_free_rad_s,  # noqa: E731
                                                        rewards.yaw_rate, DT)[0]
    assert cost(2.0, 6.0) < -1.0 and cost(14.0, 6.0) < -100.0 and cost(1.0, 1.6) == 0.0


def test_a_negative_free_yaw_rate_fails_naming_the_key():
    from ascento_core.config import ConfigError
    from ascento_train.config import load_train_config

    with pytest.raises(ConfigError, match="rewards.yaw_rate_free_rad_s"):
        load_train_config(overrides={"rewards": {"yaw_rate_free_rad_s": -1.0}})


def test_pos_bias_per_column_switches_each_column_on_its_own_episodes():
    switch = R.ColumnPosBiasSwitch(num_columns=3, best_episode_sum=10.0, fraction=0.5,
                                   window_episodes=2)
    switch.update(np.array([9.0, 1.0, 8.0]), np.array([1, 0, 1]))  # column 1: mean 8.5 >= 5
    assert switch.consume_switch_event()
    assert "column 1 (running mean of #1 8.50) >= 5.00; still on for columns [0, 2]" in switch.describe()
    assert not switch.consume_switch_event()  # the first call consumed the event
    np.testing.assert_array_equal(switch.active_envs(np.array([0, 1, 2, 1])),
                                  [True, False, True, False])
    switch.update(np.array([2.0, 9.0]), np.array([0, 2]))  # column 0 [1, 2]: 1.5; column 2: 1 episode
    assert switch.active and not switch.consume_switch_event()
    with pytest.raises(ValueError, match="episode sums"):
        switch.update(np.array([1.0]), np.array([0, 2]))
    # A checkpoint round trip keeps each column's state; a single switch's state restarts them.
    again = R.ColumnPosBiasSwitch(3, 10.0, 0.5, 2)
    again.load_state_dict(switch.state_dict())
    np.testing.assert_array_equal(again.active_envs(np.arange(3)), [True, False, True])
    assert again.switches[0].history == [1.0, 2.0] and not again.restarted_from_single_switch
    fresh = R.ColumnPosBiasSwitch(3, 10.0, 0.5, 2)
    fresh.load_state_dict({"history": [9.0], "active": False})
    assert fresh.restarted_from_single_switch and fresh.active_envs(np.arange(3)).all()
    with pytest.raises(ValueError, match="pos_bias_per_column"):
        R.PosBiasSwitch(10.0, 0.5, 2).load_state_dict(switch.state_dict())
    with pytest.raises(ValueError, match="for 3 columns, this terrain 2"):
        R.ColumnPosBiasSwitch(2, 10.0, 0.5, 2).load_state_dict(switch.state_dict())


def test_env_pays_pos_bias_only_on_columns_whose_switch_is_on():
    import torch

    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    env = AscentoStairEnv(small_config(rewards={"pos_bias_per_column": True}))
    assert isinstance(env.pos_bias_switch, R.ColumnPosBiasSwitch)
    env.pos_bias_switch.switches[0].active = False  # the stairs column
    for _ in range(5):
        env.step(torch.zeros(env.num_envs, 6))
    paid = env.episode_sums["pos_bias"]
    on_stairs = env.curriculum.columns == 0
    assert on_stairs.any() and (~on_stairs).any()
    assert np.all(paid[on_stairs] == 0.0)
    assert np.any(paid[~on_stairs] != 0.0)


def test_approach_speed_by_hand():
    # Allowed speed k * d with k = 2 /s: 0.2 m/s at 0.1 m, 1.0 m/s at 0.5 m, 4 m/s at 2 m.
    speed = np.array([0.0, 0.9, 0.9, 0.15, 1.5, 3.0])
    distance = np.array([0.05, 0.1, 0.5, 0.1, 0.5, 2.0])
    got = R.approach_speed(speed, distance, 2.0, -2.0, DT)
    np.testing.assert_allclose(got, [0.0, -2.0 * DT * 0.49, 0.0, 0.0, -2.0 * DT * 0.25, 0.0])


def test_approach_brake_overlay_makes_an_overshoot_cost_and_a_braked_arrival_free():
    # The overshoot that v10's misses show (0.9 m/s through 10 cm of the goal for 0.2 s)
    # costs something; an arrival that brakes on the v = 2 d profile from 1 m costs nothing.
    from ascento_core.paths import config_file
    from ascento_train.config import load_train_config

    rewards = load_train_config(overlays=[config_file("ascento_train", "approach_brake.yaml")]
                                ).rewards
    assert load_train_config().rewards.approach_speed == 0.0
    k, coeff = rewards.approach_speed_per_s, rewards.approach_speed
    steps = int(0.2 / DT)
    overshoot = steps * R.approach_speed(np.array([0.9]), np.array([0.1]), k, coeff, DT)[0]
    assert overshoot < -0.1
    distance = 1.0 * np.exp(-k * DT * np.arange(int(6.0 / DT)))
    braked = R.approach_speed(k * distance, distance, k, coeff, DT)
    assert np.all(braked == 0.0)


def test_env_pays_approach_speed_on_its_own_state_and_only_when_configured():
    import torch

    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    env = AscentoStairEnv(small_config(rewards={"approach_speed": -2.0, "approach_speed_per_s": 2.0},
                                       randomization={"push_max_speed_m_s": 0.0}))
    env.reset()
    ids = np.arange(env.num_envs)
    to_goal = env.goal_xy - env.physics.qpos[:, :2]
    qvel = env.physics.qvel.copy()
    qvel[:, :2] = 1.5 * to_goal / np.linalg.norm(to_goal, axis=1, keepdims=True)  # 1.5 m/s at it
    env.physics.set_state(ids, env.physics.qpos.copy(), qvel)
    env.episode_sums = {}
    env.step(torch.zeros(env.num_envs, 6))
    paid = env.episode_sums["approach_speed"]
    speed = np.linalg.norm(env.physics.qvel[:, :2], axis=1)
    distance = np.linalg.norm(env.goal_xy - env.physics.qpos[:, :2], axis=1)
    np.testing.assert_allclose(paid, R.approach_speed(speed, distance, 2.0, -2.0, env.dt),
                               rtol=1e-9, atol=1e-12)
    assert np.any(paid < 0.0)
    default = AscentoStairEnv(small_config())
    default.step(torch.zeros(default.num_envs, 6))
    assert "position" in default.episode_sums and "approach_speed" not in default.episode_sums


def test_beside_goal_by_hand():
    # Goal ahead, beside, behind, beside at 45 deg; inside the inner radius; beyond near_goal.
    bearing = np.array([0.0, np.pi / 2, np.pi, -np.pi / 4, np.pi / 2, np.pi / 2])
    distance = np.array([0.3, 0.3, 0.3, 0.2, 0.05, 0.8])
    got = R.beside_goal(bearing, distance, 0.1, 0.5, 0.3, DT)
    np.testing.assert_allclose(got, [0.0, -0.3 * DT, 0.0, -0.3 * DT * np.sqrt(0.5), 0.0, 0.0],
                               atol=1e-15)


def test_env_pays_beside_goal_on_the_bearing_it_keeps_and_only_when_configured():
    import torch

    from ascento_core.math3d import wrap_angle, yaw_from_quat
    from ascento_core.paths import config_file
    from ascento_train.config import load_train_config
    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    assert load_train_config(overlays=[config_file("ascento_train", "beside_goal.yaml")]
                             ).rewards.beside_goal == 0.5
    env = AscentoStairEnv(small_config(rewards={"beside_goal": 0.5, "beside_goal_inner_m": 0.1,
                                                "near_goal_m": 5.0}))
    env.reset()
    env.episode_sums = {}
    env.step(torch.zeros(env.num_envs, 6))
    state = env.physics.qpos
    to_goal = env.goal_xy - state[:, :2]
    bearing = wrap_angle(np.arctan2(to_goal[:, 1], to_goal[:, 0]) - yaw_from_quat(state[:, 3:7]))
    distance = np.linalg.norm(to_goal, axis=1)
    np.testing.assert_allclose(env.episode_sums["beside_goal"],
                               R.beside_goal(bearing, distance, 0.1, 5.0, 0.5, env.dt), atol=1e-12)
    assert np.any(env.episode_sums["beside_goal"] < 0.0)
    default = AscentoStairEnv(small_config())
    default.step(torch.zeros(default.num_envs, 6))
    assert "beside_goal" not in default.episode_sums


def test_hold_heading_only_while_holding():
    error = np.array([0.5, -0.3, 1.0, 0.0])
    holding = np.array([True, True, False, True])
    got = R.hold_heading(error, holding, 1.0, DT)
    np.testing.assert_allclose(got, [-DT * 0.5, -DT * 0.3, 0.0, 0.0])


def test_env_pays_hold_heading_through_the_hold_phase_and_not_after_the_go():
    import torch

    from ascento_core.math3d import wrap_angle, yaw_from_quat
    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    env = AscentoStairEnv(small_config(
        rewards={"hold_heading": 1.0},
        task={"hold_then_go_fraction": 1.0, "hold_then_go_s": [0.1, 0.1],
              "hold_position_fraction": 0.0},
        randomization={"push_max_speed_m_s": 0.0}))
    go_steps = int(round(0.1 / env.dt))
    hold_yaw = env.goal_yaw.copy()
    assert not np.allclose(env.pending_goal_yaw, hold_yaw), "the go changes the goal heading"
    still = torch.zeros(env.num_envs, 6)
    expected = np.zeros(env.num_envs)
    for _ in range(go_steps):  # the go is applied after the reward of step go_steps
        _, _, done, _ = env.step(still)
        assert not done.any()
        expected -= env.dt * np.abs(wrap_angle(hold_yaw - yaw_from_quat(env.physics.qpos[:, 3:7])))
    assert (expected < 0).all()
    np.testing.assert_allclose(env.episode_sums["hold_heading"], expected, rtol=1e-9)
    for _ in range(3):
        env.step(still)
    np.testing.assert_allclose(env.episode_sums["hold_heading"], expected, rtol=1e-9)
    # A hold-position episode pays it for the whole episode.
    env = AscentoStairEnv(small_config(
        rewards={"hold_heading": 1.0},
        task={"hold_position_fraction": 1.0, "hold_heading_error_rad": [0.5, 0.5]},
        randomization={"push_max_speed_m_s": 0.0}))
    for _ in range(go_steps + 3):
        env.step(still)
    # About 0.5 rad off for each of the steps (standing still turns nothing).
    np.testing.assert_allclose(env.episode_sums["hold_heading"], -0.5 * env.dt * (go_steps + 3),
                               rtol=0.2)


def test_contact_count_by_hand():
    in_contact = np.array([[False, False], [True, False], [True, True]])
    assert R.contact_count(in_contact, -1.0, 0.02).tolist() == pytest.approx([0.0, -0.02, -0.04])


def test_env_pays_thigh_contact_only_when_configured_on_the_thighs_it_reads():
    from ascento_train.env import AscentoStairEnv
    from conftest import small_config
    import torch

    off = AscentoStairEnv(small_config(ppo={"num_envs": 4}))
    off.step(torch.zeros(off.num_envs, 6))
    assert "thigh_contact" not in off.episode_sums
    env = AscentoStairEnv(small_config(rewards={"thigh_contact": -1.0},
                                       task={"terminate_on_thigh_contact": False},
                                       ppo={"num_envs": 4}))
    env.step(torch.zeros(env.num_envs, 6))
    s = env._read_state()
    s["body_contacts"] = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                                   [0.0, 1.0, 1.0]])  # none, base only, one thigh, both
    _, terms = env._rewards(s, np.zeros((4, 6)))
    assert terms["thigh_contact"].tolist() == pytest.approx([0.0, 0.0, -env.dt, -2 * env.dt])


def test_retreat_by_hand():
    # Goal along +x from the base. Away at 0.5 m/s; toward; sideways; away at 45 deg; away but
    # within near_goal; away on a tile that is not active; at the goal (no direction).
    v = np.array([[-0.5, 0.0], [0.8, 0.0], [0.0, 0.6], [-0.3, 0.3], [-0.5, 0.0], [-0.5, 0.0],
                  [-0.5, 0.0]])
    to_goal = np.array([[2.0, 0.0]] * 6 + [[0.0, 0.0]])
    distance = np.array([2.0, 2.0, 2.0, 2.0, 0.4, 2.0, 0.0])
    active = np.array([True, True, True, True, True, False, True])
    got = R.retreat(v, to_goal, distance, 0.5, active, -2.0, DT)
    np.testing.assert_allclose(got, [-2.0 * DT * 0.5, 0.0, 0.0, -2.0 * DT * 0.3, 0.0, 0.0, 0.0],
                               atol=1e-15)


def test_retreat_cost_overlay_prices_a_run_up_and_refuses_a_reward():
    # A 0.5 m back-off at 0.5 m/s costs 1 per episode under the overlay (2 per metre); the key
    # is off by default, and a positive coefficient (paying for driving away) fails naming it.
    from ascento_core.paths import config_file
    from ascento_train.config import ConfigError, load_train_config

    assert load_train_config().rewards.retreat == 0.0
    rewards = load_train_config(overlays=[config_file("ascento_train", "retreat_cost.yaml")]
                                ).rewards
    steps = int(1.0 / DT)
    one = R.retreat(np.array([[-0.5, 0.0]]), np.array([[1.5, 0.0]]), np.array([1.5]),
                    rewards.near_goal_m, np.array([True]), rewards.retreat, DT)[0]
    assert steps * one == pytest.approx(-1.0)
    with pytest.raises(ConfigError, match="rewards.retreat"):
        load_train_config(overrides={"rewards": {"retreat": 1.0}})


def test_env_pays_retreat_on_stairs_tiles_only_and_only_when_configured():
    import torch

    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    env = AscentoStairEnv(small_config(rewards={"retreat": -2.0},
                                       randomization={"push_max_speed_m_s": 0.0}))
    env.reset()
    ids = np.arange(env.num_envs)
    to_goal = env.goal_xy - env.physics.qpos[:, :2]
    qvel = env.physics.qvel.copy()
    qvel[:, :2] = -1.0 * to_goal / np.linalg.norm(to_goal, axis=1, keepdims=True)  # away, 1 m/s
    env.physics.set_state(ids, env.physics.qpos.copy(), qvel)
    env.episode_sums = {}
    env.step(torch.zeros(env.num_envs, 6))
    paid = env.episode_sums["retreat"]
    v_xy = env.physics.qvel[:, :2]
    to_goal = env.goal_xy - env.physics.qpos[:, :2]
    on_stairs = env.tiles.stairs[env.tile_ids]
    far = np.linalg.norm(to_goal, axis=1) > env.cfg.rewards.near_goal_m
    assert (on_stairs & far).any() and (~on_stairs & far).any()
    np.testing.assert_allclose(paid, R.retreat(v_xy, to_goal, np.linalg.norm(to_goal, axis=1),
                                               env.cfg.rewards.near_goal_m, on_stairs, -2.0,
                                               env.dt), rtol=1e-9, atol=1e-12)
    assert np.all(paid[on_stairs & far] < 0.0) and np.all(paid[~on_stairs] == 0.0)
    default = AscentoStairEnv(small_config())
    default.step(torch.zeros(default.num_envs, 6))
    assert "retreat" not in default.episode_sums


def test_speed_toward_goal_and_stall_on_it_by_hand():
    # Goal along +x. Forward at 0.2 m/s; back at 0.2 (the to and fro before a riser); sideways
    # at 0.3; forward at 45 deg, 0.2 m/s in all; at the goal (no direction).
    v = np.array([[0.2, 0.0], [-0.2, 0.0], [0.0, 0.3], [0.2 / np.sqrt(2), 0.2 / np.sqrt(2)],
                  [0.5, 0.0]])
    to_goal = np.array([[2.0, 0.0]] * 4 + [[0.0, 0.0]])
    distance = np.array([2.0, 2.0, 2.0, 2.0, 0.0])
    toward = R.speed_toward_goal(v, to_goal, distance)
    np.testing.assert_allclose(toward, [0.2, -0.2, 0.0, 0.2 / np.sqrt(2), 0.0], atol=1e-15)
    # #3 on it: every case but the straight 0.2 m/s and the 45 deg one stalls (the last is
    # within near_goal); by |v| none of them would.
    np.testing.assert_allclose(R.stall(toward, distance, 0.1, 0.5, 1.0, DT),
                               [0.0, -DT, -DT, 0.0, 0.0])
    np.testing.assert_allclose(R.stall(np.linalg.norm(v, axis=1), distance, 0.1, 0.5, 1.0, DT),
                               0.0)


def test_env_stalls_on_progress_on_stairs_tiles_only_and_only_when_configured():
    import torch

    from ascento_core.paths import config_file
    from ascento_train.config import load_train_config
    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    assert load_train_config().rewards.stall_on_progress is False
    assert load_train_config(overlays=[config_file("ascento_train", "stall_on_progress.yaml")]
                             ).rewards.stall_on_progress is True
    paid = {}
    for on in (False, True):
        env = AscentoStairEnv(small_config(rewards={"stall_on_progress": on},
                                           randomization={"push_max_speed_m_s": 0.0}), seed=3)
        env.reset()
        ids = np.arange(env.num_envs)
        to_goal = env.goal_xy - env.physics.qpos[:, :2]
        across = np.stack([-to_goal[:, 1], to_goal[:, 0]], axis=1)
        qvel = env.physics.qvel.copy()
        qvel[:, :2] = 0.6 * across / np.linalg.norm(across, axis=1, keepdims=True)  # sideways
        env.physics.set_state(ids, env.physics.qpos.copy(), qvel)
        env.episode_sums = {}
        env.step(torch.zeros(env.num_envs, 6))
        v_xy = env.physics.qvel[:, :2]
        to_goal = env.goal_xy - env.physics.qpos[:, :2]
        distance = np.linalg.norm(to_goal, axis=1)
        on_stairs = env.tiles.stairs[env.tile_ids]
        measured = np.where(on_stairs & on, R.speed_toward_goal(v_xy, to_goal, distance),
                            np.linalg.norm(v_xy, axis=1))
        np.testing.assert_allclose(env.episode_sums["stall"],
                                   R.stall(measured, distance, env.cfg.rewards.stall_speed_m_s,
                                           env.cfg.rewards.near_goal_m, env.cfg.rewards.stall,
                                           env.dt), atol=1e-12)
        paid[on] = env.episode_sums["stall"].copy()
        far = distance > env.cfg.rewards.near_goal_m
        fast = np.linalg.norm(v_xy, axis=1) > env.cfg.rewards.stall_speed_m_s
        sideways = np.abs(R.speed_toward_goal(v_xy, to_goal, distance)) < 0.1
        stairs_case = on_stairs & far & fast & sideways
        assert stairs_case.any() and (~on_stairs & far & fast).any()
    # Sideways and fast on a stairs tile: a stall by progress, not by |v|; elsewhere the same.
    assert np.all(paid[True][stairs_case] < 0.0) and np.all(paid[False][stairs_case] == 0.0)
    np.testing.assert_array_equal(paid[True][~on_stairs], paid[False][~on_stairs])


def test_thigh_clearance_by_hand():
    # Margin 5 cm: one thigh clear and one at half the margin; one touching and one below the
    # surface (a capsule pressed in: still 1, not more); the same on an inactive env.
    clearance = np.array([[0.10, 0.025], [0.0, -0.01], [0.0, 0.0]])
    active = np.array([True, True, False])
    got = R.thigh_clearance(clearance, 0.05, active, -2.0, DT)
    np.testing.assert_allclose(got, [-2.0 * DT * 0.5, -2.0 * DT * 2.0, 0.0], atol=1e-15)


def test_thigh_clearance_geometry_matches_mujocos_capsules_in_any_pose():
    import mujoco

    from ascento_core.math3d import quat_from_axis_angle
    from ascento_core.paths import models_dir
    from ascento_train.env import THIGH_GEOMS, ThighGeometry

    model = mujoco.MjModel.from_xml_path(str(models_dir() / "ascento" / "ascento.xml"))
    geometry = ThighGeometry.from_model(model, points=2)  # the capsule's two end centres
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for _ in range(20):
        mujoco.mj_resetDataKeyframe(model, data, 0)
        data.qpos[:3] = rng.uniform([-2, -2, 0.2], [2, 2, 0.6])
        axis = rng.normal(size=3)
        data.qpos[3:7] = quat_from_axis_angle(axis / np.linalg.norm(axis), np.array(rng.uniform(-0.6, 0.6)))
        data.qpos[geometry.qpos_adr] = rng.uniform(-1.6, 0.8, size=2)
        mujoco.mj_forward(model, data)
        ground = 0.07  # a level floor 7 cm up
        got = geometry.clearance_m(data.qpos[None].copy(), lambda x, y: np.full_like(x, ground))
        for side, name in enumerate(THIGH_GEOMS):
            g = model.geom(name).id
            rot = data.geom_xmat[g].reshape(3, 3)
            ends = [data.geom_xpos[g] + rot @ [0.0, 0.0, h] for h in (-model.geom_size[g][1],
                                                                      model.geom_size[g][1])]
            lowest = min(e[2] for e in ends) - model.geom_size[g][0]
            assert got[0, side] == pytest.approx(lowest - ground, abs=1e-9)


def test_env_pays_thigh_clearance_on_stairs_tiles_only_and_only_when_configured():
    import torch

    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    off = AscentoStairEnv(small_config())
    off.step(torch.zeros(off.num_envs, 6))
    assert "thigh_clearance" not in off.episode_sums
    # A margin above the thighs' standing clearance (~0.16 m): every env is short of it.
    env = AscentoStairEnv(small_config(rewards={"thigh_clearance": -1.0,
                                                "thigh_clearance_margin_m": 0.5}))
    env.step(torch.zeros(env.num_envs, 6))
    s = env._read_state()
    _, terms = env._rewards(s, np.zeros((env.num_envs, 6)))
    clearance = env.thighs.clearance_m(
        s["qpos"], lambda x, y: env.tiles.heights.lookup(env.tile_ids, x, y))
    on_stairs = env.tiles.stairs[env.tile_ids]
    assert on_stairs.any() and (~on_stairs).any()
    np.testing.assert_allclose(terms["thigh_clearance"],
                               R.thigh_clearance(clearance, 0.5, on_stairs, -1.0, env.dt))
    assert np.all(terms["thigh_clearance"][on_stairs] < 0.0)
    assert np.all(terms["thigh_clearance"][~on_stairs] == 0.0)
    assert np.all((clearance > 0.05) & (clearance < 0.5))


def test_thigh_clearance_overlay_loads_and_a_reward_for_closeness_is_refused():
    from ascento_core.paths import config_file
    from ascento_train.config import ConfigError, load_train_config

    assert load_train_config().rewards.thigh_clearance == 0.0
    rewards = load_train_config(overlays=[config_file("ascento_train", "thigh_clearance.yaml")]
                                ).rewards
    assert rewards.thigh_clearance < 0.0 and rewards.thigh_clearance_stairs_only
    potential = load_train_config(overlays=[config_file("ascento_train",
                                                        "thigh_clearance_potential.yaml")]).rewards
    assert potential.thigh_clearance < 0.0 and potential.thigh_clearance_potential
    with pytest.raises(ConfigError, match="rewards.thigh_clearance"):
        load_train_config(overrides={"rewards": {"thigh_clearance": 1.0}})
    with pytest.raises(ConfigError, match="rewards.thigh_clearance_margin_m"):
        load_train_config(overrides={"rewards": {"thigh_clearance_margin_m": 0.0}})


def test_potential_change_by_hand_pays_the_change_and_nothing_on_an_episodes_first_step():
    # Two envs over four steps: one approaches the riser and touches (0 -> 0.5 -> 1.0 -> 1.0),
    # one backs away (first step after a reset, then 0.8 -> 0.2).
    before = np.array([np.nan, np.nan])
    paid = []
    for now in ([0.0, 0.8], [0.5, 0.8], [1.0, 0.2], [1.0, 0.2]):
        paid.append(R.potential_change(np.array(now), before))
        before = np.array(now)
    np.testing.assert_allclose(paid, [[0.0, 0.0], [0.5, 0.0], [0.5, -0.6], [0.0, 0.0]])
    # Summed over an episode: the last potential minus the first, whatever the path.
    assert np.sum(paid, axis=0) == pytest.approx([1.0, -0.6])
    assert R.thigh_shortfall(np.array([[0.1, 0.025], [0.0, -0.02]]), 0.05,
                             np.array([True, False])).tolist() == [0.5, 0.0]


def test_env_pays_the_potential_thigh_clearance_as_the_change_of_the_shortfall():
    import torch

    from ascento_train.env import AscentoStairEnv

    from conftest import small_config

    env = AscentoStairEnv(small_config(rewards={"thigh_clearance": -3.0,
                                                "thigh_clearance_margin_m": 0.5,
                                                "thigh_clearance_potential": True},
                                       randomization={"push_max_speed_m_s": 0.0}))
    env.reset()
    on_stairs = env.tiles.stairs[env.tile_ids]
    assert on_stairs.any() and (~on_stairs).any()

    def shortfall():
        c = env.thighs.clearance_m(env.physics.qpos,
                                   lambda x, y: env.tiles.heights.lookup(env.tile_ids, x, y))
        return R.thigh_shortfall(c, 0.5, on_stairs)

    env.episode_sums = {}
    env.step(torch.zeros(env.num_envs, 6))  # each episode's first step: nothing
    assert np.all(env.episode_sums["thigh_clearance"] == 0.0)
    first = shortfall()
    for _ in range(3):
        env.step(torch.zeros(env.num_envs, 6))
    running = env.step_count == 4  # no reset in between
    assert running.sum() >= 2
    np.testing.assert_allclose(env.episode_sums["thigh_clearance"][running],
                               -3.0 * (shortfall() - first)[running], atol=1e-12)
    assert np.all(env.episode_sums["thigh_clearance"][~on_stairs & running] == 0.0)
