"""Curriculum: promotion within 20 cm, demotion beyond 50 cm, random level at the top."""
import numpy as np

from ascento_train.curriculum import Curriculum


def make(num_envs=6, levels=12):
    return Curriculum(num_envs, 3, levels, 0, 0.2, 0.5, np.random.default_rng(0))


def test_columns_spread_evenly_and_start_at_the_easiest_level():
    c = make()
    assert c.columns.tolist() == [0, 1, 2, 0, 1, 2]
    assert (c.levels == 0).all()


def test_promotion_demotion_and_floor():
    c = make()
    c.levels[:] = [3, 3, 3, 0, 5, 5]
    c.update(np.arange(6), np.array([0.1, 0.3, 0.6, 0.9, 0.19, np.inf]))
    assert c.levels.tolist() == [4, 3, 2, 0, 6, 4]


def test_top_level_success_moves_to_a_random_level():
    c = make(num_envs=400)
    c.levels[:] = 11
    c.update(np.arange(400), np.zeros(400))
    assert c.randomized_at_top == 400
    assert c.levels.min() >= 0 and c.levels.max() <= 11
    assert len(np.unique(c.levels)) > 6  # spread, not all promoted past the top
    c.levels[:] = 11
    c.update(np.arange(400), np.full(400, 0.3))  # neither success nor failure: stays
    assert (c.levels == 11).all()
