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
