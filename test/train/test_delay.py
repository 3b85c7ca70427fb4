"""Delay randomization: with probability p the actor sees the previous step's observation."""
import numpy as np

from ascento_train.env import DelayRandomizer


def frames(n, k):
    return [np.full((n, 3), float(i)) for i in range(k)]


def test_probability_one_gives_the_previous_observation_except_after_a_reset():
    d = DelayRandomizer(1.0, np.random.default_rng(0))
    obs = frames(4, 3)
    no_reset = np.zeros(4, dtype=bool)
    assert (d.apply(obs[0], no_reset) == 0.0).all()  # nothing earlier: current
    fresh = np.array([False, True, False, False])
    out = d.apply(obs[1], fresh)
    assert out[:, 0].tolist() == [0.0, 1.0, 0.0, 0.0]
    out = d.apply(obs[2], no_reset)
    assert (out == 1.0).all()


def test_probability_zero_never_delays():
    d = DelayRandomizer(0.0, np.random.default_rng(0))
    for i, o in enumerate(frames(5, 4)):
        assert (d.apply(o, np.zeros(5, dtype=bool)) == i).all()


def test_half_probability_delays_about_half_of_the_envs():
    d = DelayRandomizer(0.5, np.random.default_rng(1))
    n = 20000
    d.apply(np.zeros((n, 1)), np.zeros(n, dtype=bool))
    out = d.apply(np.ones((n, 1)), np.zeros(n, dtype=bool))
    assert abs((out == 0.0).mean() - 0.5) < 0.02
    assert abs(d.delayed_fraction - 0.5) < 0.02


def test_env_disturbances_default_to_training_and_can_be_chosen_one_by_one():
    import pytest

    from ascento_train.env import AscentoStairEnv
    from conftest import small_config

    config = small_config(randomization={"delay_probability": 0.5, "observation_noise_level": 1.0,
                                         "push_max_speed_m_s": 0.5})
    training = AscentoStairEnv(config)
    assert training.disturbances == {"noise", "delay", "pushes"}
    assert training.delay.probability == 0.5 and training.noise_level == 1.0
    evaluation = AscentoStairEnv(config, training=False)
    assert evaluation.disturbances == set()
    assert evaluation.delay.probability == 0.0 and evaluation.noise_level == 0.0
    delayed = AscentoStairEnv(config, training=False, disturbances=("delay",))
    assert delayed.delay.probability == 0.5 and delayed.noise_level == 0.0
    # Pushes only where asked for: every env's push timer run out, one step each.
    for env, pushed in ((delayed, 0), (AscentoStairEnv(config, training=False,
                                                       disturbances=("pushes",)), 8)):
        env.reset()
        env.push_timer_s[:] = 0.0
        before = env.counters["pushes"]
        env._apply_pushes()
        assert env.counters["pushes"] - before == pushed
    with pytest.raises(ValueError, match="wind"):
        AscentoStairEnv(config, training=False, disturbances=("wind",))


def test_an_undisturbed_share_of_training_episodes_sees_the_clean_observation_and_no_pushes():
    import pytest

    from ascento_core.config import ConfigError
    from ascento_core.observation import observation_size
    from ascento_train.env import AscentoStairEnv
    from conftest import small_config

    import torch

    n_actor = observation_size()

    def run(fraction, num_envs=8, steps=5):
        env = AscentoStairEnv(small_config(
            ppo={"num_envs": num_envs},
            randomization={"delay_probability": 0.5, "observation_noise_level": 1.0,
                           "undisturbed_episode_fraction": fraction}))
        env.reset()
        same = np.ones(num_envs, dtype=bool)
        for _ in range(steps):
            obs, *_ = env.step(torch.zeros(num_envs, 6))
            # The critic's first terms are the actor's, noise-free and never delayed.
            same &= np.isclose(obs["policy"].numpy(),
                               obs["critic"].numpy()[:, :n_actor], atol=1e-6).all(axis=1)
        env.push_timer_s[:] = 0.0
        before = env.counters["pushes"]
        env._apply_pushes()
        return env, same, env.counters["pushes"] - before

    env, same, pushes = run(1.0)
    assert env.undisturbed.all() and same.all() and pushes == 0
    env, same, pushes = run(0.0)
    assert not env.undisturbed.any() and not same.any() and pushes == 8
    env, same, pushes = run(0.5, num_envs=64, steps=3)
    assert 16 <= env.undisturbed.sum() <= 48
    # Exactly the undisturbed episodes see the clean observation, and only they go unpushed.
    assert (same == env.undisturbed).all() and pushes == int((~env.undisturbed).sum())
    with pytest.raises(ConfigError, match="undisturbed_episode_fraction"):
        small_config(randomization={"undisturbed_episode_fraction": 1.5})
