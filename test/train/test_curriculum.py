"""Curriculum: promotion within 20 cm, demotion beyond 50 cm, random level at the top."""
import numpy as np
import pytest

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


def test_column_weights_give_each_column_its_share_interleaved():
    from ascento_train.curriculum import column_assignment
    cols = column_assignment(512, 6, [2, 2, 1, 1, 1, 1])
    assert np.bincount(cols, minlength=6).tolist() == [128, 128, 64, 64, 64, 64]
    # any prefix is spread like the whole (no block of one column first)
    assert np.bincount(cols[:64], minlength=6).tolist() == [16, 16, 8, 8, 8, 8]
    odd = column_assignment(7, 3, [1, 1, 1])
    assert sorted(np.bincount(odd).tolist()) == [2, 2, 3]
    assert column_assignment(6, 3, []).tolist() == [0, 1, 2, 0, 1, 2]
    for bad in ([1, 1], [0, 0, 0], [-1, 1, 1]):
        with pytest.raises(ValueError, match="column weights"):
            column_assignment(6, 3, bad)


def test_loading_levels_saved_with_other_columns_moves_envs_at_their_new_columns_levels():
    saved = make()
    saved.levels[:] = [4, 5, 6, 7, 8, 9]  # columns 0, 1, 2, 0, 1, 2
    saved_pool = {c: set(saved.levels[saved.columns == c].tolist()) for c in range(3)}
    weighted = Curriculum(6, 3, 12, 0, 0.2, 0.5, np.random.default_rng(0), [2, 1, 1])
    weighted.load_state_dict(saved.state_dict())
    same = weighted.columns == saved.columns
    assert weighted.reassigned_on_load == int((~same).sum()) > 0
    assert (weighted.levels[same] == saved.levels[same]).all()
    # a moved env never keeps the level of its old column, nor restarts at 0
    for env in np.flatnonzero(~same):
        assert weighted.levels[env] in saved_pool[weighted.columns[env]]
    assert (weighted.levels[~same] > 0).all()
    # a column the checkpoint had no env on starts afresh
    saved_two = Curriculum(6, 3, 12, 0, 0.2, 0.5, np.random.default_rng(0), [1, 1, 0])
    saved_two.levels[:] = 9
    equal = make()
    equal.load_state_dict(saved_two.state_dict())
    assert (equal.levels[equal.columns == 2] == 0).all()
    assert (equal.levels[equal.columns != 2] == 9).all()
    plain = make()
    plain.load_state_dict(saved.state_dict())
    assert plain.reassigned_on_load == 0 and plain.levels.tolist() == [4, 5, 6, 7, 8, 9]


def test_loading_into_more_envs_draws_each_level_from_its_own_column():
    saved = make(num_envs=6)
    saved.levels[:] = [4, 9, 2, 5, 10, 3]  # columns 0, 1, 2, 0, 1, 2
    wide = make(num_envs=60)
    wide.load_state_dict(saved.state_dict())
    assert wide.resized_on_load == (6, 60)
    pools = {0: {4, 5}, 1: {9, 10}, 2: {2, 3}}
    for c, pool in pools.items():
        drawn = set(wide.levels[wide.columns == c].tolist())
        assert drawn == pool  # 20 draws from 2 values: both appear (seeded)
    narrow = make(num_envs=3)
    narrow.load_state_dict(saved.state_dict())
    assert narrow.resized_on_load == (6, 3)
    assert [narrow.levels[c] in pools[c] for c in range(3)] == [True] * 3
    same = make(num_envs=6)
    same.load_state_dict(saved.state_dict())
    assert same.resized_on_load is None


def test_an_env_built_at_given_levels_copies_each_envs_model_once():
    import numpy as np

    from ascento_train.env import AscentoStairEnv
    from conftest import small_config

    levels = np.array([1, 0, 1, 1, 0, 0, 1, 0])
    env = AscentoStairEnv(small_config(), initial_levels=levels)
    assert (env.curriculum.levels == levels).all()
    expected = env.tiles.index(env.curriculum.columns, levels)
    assert (env.physics.env_tiles == expected).all()
    models = list(env.physics.models)
    env.reset()  # the tiles are already the levels' tiles: no model is replaced
    assert all(a is b for a, b in zip(models, env.physics.models))
    with pytest.raises(ValueError, match="initial_levels"):
        AscentoStairEnv(small_config(), initial_levels=np.array([0, 2, 0, 0, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match="initial_levels"):
        AscentoStairEnv(small_config(), initial_levels=np.zeros(3, dtype=int))


def test_column_floor_holds_at_start_demotion_top_draw_and_load():
    floors = [0, 7, 0]
    c = Curriculum(300, 3, 12, 0, 0.2, 0.5, np.random.default_rng(0), None, floors)
    high = c.columns == 1
    assert (c.levels[high] == 7).all() and (c.levels[~high] == 0).all()
    c.update(np.arange(300), np.full(300, np.inf))  # every env demoted
    assert (c.levels[high] == 7).all() and (c.levels[~high] == 0).all()
    c.levels[:] = 11
    c.update(np.arange(300), np.zeros(300))  # every env succeeds at the top
    assert c.levels[high].min() == 7 and len(np.unique(c.levels[high])) == 5
    assert c.levels[~high].min() < 7  # the other columns keep the whole range
    saved = Curriculum(300, 3, 12, 0, 0.2, 0.5, np.random.default_rng(1))
    saved.levels[:] = 3
    c.load_state_dict(saved.state_dict())
    assert c.raised_to_floor_on_load == int(high.sum())
    assert (c.levels[high] == 7).all() and (c.levels[~high] == 3).all()
    for bad in ([0, 7], [0, 12, 0], [0, -1, 0]):
        with pytest.raises(ValueError, match="column min levels"):
            Curriculum(6, 3, 12, 0, 0.2, 0.5, np.random.default_rng(0), None, bad)


def test_column_floor_is_validated_at_startup_naming_the_key():
    from ascento_core.config import ConfigError
    from ascento_train.config import load_train_config
    with pytest.raises(ConfigError, match="terrain.column_min_levels"):
        load_train_config(overrides={"terrain": {"column_min_levels": [0, 7]}})
    with pytest.raises(ConfigError, match="terrain.column_min_levels"):
        load_train_config(overrides={"terrain": {"column_min_levels": [0, 12, 0, 0, 0, 0]}})
    config = load_train_config(overrides={"terrain": {"column_min_levels": [0, 7, 0, 0, 0, 0]}})
    assert config.terrain.column_min_levels == [0, 7, 0, 0, 0, 0]


def test_replay_plays_a_lower_level_only_for_eligible_envs_above_their_floor():
    c = Curriculum(3000, 3, 12, 0, 0.2, 0.5, np.random.default_rng(0), None, [0, 4, 0])
    c.levels[:] = 9
    c.levels[:6] = [0, 4, 0, 0, 4, 0]  # at their floors: nothing lower to play
    ids = np.arange(3000)
    eligible = c.columns != 2
    state = c.rng.bit_generator.state
    levels, replay = c.episode_levels(ids, eligible, 0.0)
    assert (levels == c.levels).all() and not replay.any()
    assert c.rng.bit_generator.state == state  # the paper's config draws nothing
    levels, replay = c.episode_levels(ids, eligible, 0.5)
    assert not replay[:6].any() and not replay[~eligible].any()
    assert (levels[~replay] == c.levels[~replay]).all()
    assert (levels[replay] < c.levels[replay]).all()
    assert (levels[replay] >= c.env_min_levels[replay]).all()
    share = replay[6:][eligible[6:]].mean()
    assert 0.45 < share < 0.55
    # uniform below the own level: every lower level down to the floor is drawn
    assert set(levels[replay & (c.columns == 0)].tolist()) == set(range(9))
    assert set(levels[replay & (c.columns == 1)].tolist()) == set(range(4, 9))
    assert (c.levels[6:] == 9).all()  # the curriculum itself is not moved


def test_replay_episodes_run_on_the_lower_tile_and_do_not_move_the_curriculum():
    from ascento_train.env import AscentoStairEnv
    from conftest import small_config

    config = small_config(terrain={"stairs_replay_fraction": 1.0},
                          task={"episode_length_s": 0.1, "reward_window_s": 0.1})
    env = AscentoStairEnv(config, initial_levels=np.ones(8, dtype=np.int64))
    replays_before = env.counters["stairs_replays"]
    env.reset()
    stairs = env.tiles.stairs[env.tiles.index(env.curriculum.columns, env.curriculum.levels)]
    stairs = stairs.astype(bool)
    assert stairs.any() and (~stairs).any()
    assert (env.replay_episode == stairs).all()
    assert (env.episode_level[stairs] == 0).all() and (env.episode_level[~stairs] == 1).all()
    assert (env.tile_ids == env.tiles.index(env.curriculum.columns, env.episode_level)).all()
    assert env.counters["stairs_replays"] - replays_before == int(stairs.sum())
    import torch
    finished = None
    for _ in range(env.max_episode_length):
        _, _, _, extras = env.step(torch.zeros(8, env.num_actions))
        finished = extras.get("episodes", finished)
    assert finished is not None and finished["replay"].tolist() == stairs.tolist()
    assert not finished["full"][stairs].any()  # not counted as the env's level's episode
    assert (env.curriculum.levels[stairs] == 1).all()
    assert env.counters["stairs_replays"] - replays_before == 2 * int(stairs.sum())
    # evaluation never replays: its cells are the levels it asks for
    evaluation = AscentoStairEnv(config, initial_levels=np.ones(8, dtype=np.int64),
                                 training=False)
    evaluation.reset()
    assert not evaluation.replay_episode.any() and (evaluation.episode_level == 1).all()


def test_replay_fraction_is_validated_at_startup_naming_the_key():
    from ascento_core.config import ConfigError
    from ascento_train.config import load_train_config
    with pytest.raises(ConfigError, match="terrain.stairs_replay_fraction"):
        load_train_config(overrides={"terrain": {"stairs_replay_fraction": 1.5}})
