"""Oblique stairs spawns (task.stairs_spawn_yaw_wide_*): a share of the stairs episodes start
turned away from the step, and the paper's protocol never does."""
import numpy as np
import pytest

from ascento_core.math3d import yaw_from_quat
from ascento_train.env import AscentoStairEnv

from conftest import small_config


def oblique_config(fraction, wide_rad=(0.4, 0.6), **task):
    return small_config(task={"stairs_spawn_yaw_wide_fraction": fraction,
                              "stairs_spawn_yaw_wide_rad": list(wide_rad),
                              "hold_position_fraction": 0.0, **task},
                        terrain={"columns": ["stairs", "slope"], "num_levels": 2,
                                 "column_env_weights": [1.0, 1.0]},
                        ppo={"num_envs": 256})


def spawn_yaws(env):
    stairs = env.tiles.stairs[env.tile_ids].astype(bool)
    return yaw_from_quat(env.physics.qpos[:, 3:7]), stairs


def test_a_fraction_of_the_stairs_spawns_is_turned_by_the_range_either_sign():
    env = AscentoStairEnv(oblique_config(0.5))
    yaw, stairs = spawn_yaws(env)
    assert stairs.sum() > 50 and (~stairs).sum() > 50
    on_stairs = np.abs(yaw[stairs])
    wide = on_stairs > env.cfg.task.spawn_yaw_noise_rad + 1e-9
    assert 0.3 < wide.mean() < 0.7, f"about half turned, got {wide.mean():.2f}"
    assert on_stairs[wide].min() >= 0.4 - 1e-9 and on_stairs[wide].max() <= 0.6 + 1e-9
    assert (yaw[stairs][wide] > 0).any() and (yaw[stairs][wide] < 0).any()
    # The goal's heading still faces up the step.
    assert np.abs(env.goal_yaw[stairs]).max() <= env.cfg.task.spawn_yaw_noise_rad + 1e-9


def test_the_default_keeps_the_paper_spawn_and_draws_nothing():
    paper = AscentoStairEnv(oblique_config(0.0), seed=3)
    yaw, stairs = spawn_yaws(paper)
    assert np.abs(yaw[stairs]).max() <= paper.cfg.task.spawn_yaw_noise_rad + 1e-9
    # Same seed, no draw: the same episodes as a config without the keys.
    plain = AscentoStairEnv(small_config(task={"hold_position_fraction": 0.0},
                                         terrain={"columns": ["stairs", "slope"], "num_levels": 2,
                                                  "column_env_weights": [1.0, 1.0]},
                                         ppo={"num_envs": 256}), seed=3)
    np.testing.assert_array_equal(plain.physics.qpos, paper.physics.qpos)


@pytest.mark.parametrize("key, value", [("stairs_spawn_yaw_wide_fraction", 1.5),
                                        ("stairs_spawn_yaw_wide_rad", [0.6, 0.1]),
                                        ("stairs_spawn_yaw_wide_rad", [0.1, 4.0])])
def test_bad_values_fail_at_startup_naming_the_key(key, value):
    with pytest.raises(Exception, match=key):
        small_config(task={key: value})


def test_the_protocol_spawns_as_the_paper_whatever_the_actor_was_trained_with(tmp_path):
    from types import SimpleNamespace

    from ascento_train.evaluate import evaluation_config
    from ascento_train.export import export_random_actor

    contract = export_random_actor(tmp_path)
    # An actor's metadata records its training config (train.py's checkpoint "config").
    recorded = SimpleNamespace(**{**vars(contract),
                                  "training": {"config": oblique_config(0.5).to_dict()}})
    assert evaluation_config(recorded).task.stairs_spawn_yaw_wide_fraction == 0.0


def test_eval_spawn_yaw_turns_every_step_trial_by_that_much(tmp_path):
    from ascento_train.evaluate import run_protocol
    from ascento_train.export import export_random_actor

    export_random_actor(tmp_path)

    def bearings(**kwargs):
        per_trial = []
        result = run_protocol(tmp_path, trials=16, heights=(0.14,), include_other=False,
                              stair_modes=(True,), per_trial=per_trial, **kwargs)
        return result, np.asarray(per_trial[0][1]["start_goal_bearing_rad"])

    result, turned = bearings(spawn_yaw_rad=0.7)
    assert result["spawn_yaw_rad"] == 0.7
    # The goal lies ahead within ~0.3 rad of facing the step, so the bearing from a spawn
    # turned 0.7 rad is 0.4-1.0 rad, on both sides.
    assert np.abs(turned).min() > 0.35 and (turned > 0).any() and (turned < 0).any()
    result, paper = bearings()
    assert result["spawn_yaw_rad"] is None and np.abs(paper).max() < 0.35
    with pytest.raises(ValueError, match="spawn-yaw-rad"):
        run_protocol(tmp_path, trials=2, heights=(0.14,), include_other=False,
                     spawn_yaw_rad=-0.1)


def test_eval_command_writes_and_records_the_turned_spawn_apart_from_the_protocol(tmp_path, capsys):
    import argparse
    import json

    from ascento_core.contract import load_contract
    from ascento_train.evaluate import add_parser
    from ascento_train.export import export_random_actor

    export_random_actor(tmp_path)
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--spawn-yaw-rad", "0.5",
                              "--trials", "2", "--heights", "0.14", "--no-other", "--record"])
    assert args.func(args) == 0
    assert "turned 0.5 rad" in (tmp_path / "eval_spawn_yaw.md").read_text()
    assert not (tmp_path / "eval.md").exists(), "the paper protocol's files stay its own"
    evaluation = load_contract(tmp_path / "metadata.json").evaluation
    assert evaluation["spawn_yaw"]["spawn_yaw_rad"] == 0.5
    assert json.loads((tmp_path / "eval_spawn_yaw.json").read_text())["spawn_yaw_rad"] == 0.5
    both = parser.parse_args(["eval", "--policy", str(tmp_path), "--spawn-yaw-rad", "0.5",
                              "--hold-first-s", "1"])
    assert both.func(both) == 2 and "one at a time" in capsys.readouterr().err


def test_the_protocol_runs_on_this_hosts_threads_whatever_the_run_trained_on(tmp_path):
    from types import SimpleNamespace

    from ascento_core.paths import config_file
    from ascento_train.config import load_train_config
    from ascento_train.evaluate import evaluation_config
    from ascento_train.export import export_random_actor

    contract = export_random_actor(tmp_path)
    side_by_side = load_train_config(overlays=[config_file("ascento_train", "side_by_side.yaml")])
    assert side_by_side.sim.physics_threads == 1 and side_by_side.run.learn_torch_threads == 1
    recorded = SimpleNamespace(**{**vars(contract),
                                  "training": {"config": side_by_side.to_dict()}})
    config, host = evaluation_config(recorded), load_train_config()
    assert config.sim.physics_threads == host.sim.physics_threads == 2
    assert (config.run.torch_threads, config.run.learn_torch_threads) == (
        host.run.torch_threads, host.run.learn_torch_threads)
