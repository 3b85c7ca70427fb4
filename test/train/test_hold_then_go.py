"""Hold-then-go episodes (task.hold_then_go_fraction) and the eval's --hold-first-s: hold at the
spawn with stair mode off, then the episode's goal and stair mode, then the full T."""
import json

import numpy as np
import pytest
import torch

from ascento_core.contract import load_contract
from ascento_train.env import AscentoStairEnv
from ascento_train.evaluate import run_protocol
from ascento_train.export import export_random_actor, update_evaluation

from conftest import small_config


def hold_config(fraction=1.0, hold_s=(0.1, 0.1), **task):
    return small_config(task={"hold_then_go_fraction": fraction, "hold_then_go_s": list(hold_s),
                              "hold_position_fraction": 0.0, "episode_length_s": 0.2,
                              "reward_window_s": 0.1, **task},
                        randomization={"push_max_speed_m_s": 0.0})


def test_the_hold_phase_has_the_spawn_as_goal_and_stair_mode_off_then_the_drawn_goal():
    env = AscentoStairEnv(hold_config())
    go_steps = int(round(0.1 / env.dt))
    assert (env.go_step == go_steps).all()
    assert (env.episode_steps == env.max_episode_length + go_steps).all()
    np.testing.assert_allclose(env.goal_xy, env.spawn_xy)
    assert (env.stair_mode == 0.0).all()
    stairs_tiles = env.tiles.stairs[env.tile_ids]
    assert stairs_tiles.any(), "the small config has a stairs column"
    np.testing.assert_array_equal(env.pending_stair_mode, stairs_tiles.astype(float))
    pending = env.pending_goal_xy.copy()
    assert np.linalg.norm(pending - env.spawn_xy, axis=1).min() > 0.05
    still = torch.zeros((env.num_envs, 6))
    for _ in range(go_steps - 1):
        env.step(still)
        np.testing.assert_allclose(env.goal_xy, env.spawn_xy)
    obs_before = env.get_observations()["policy"].clone()
    _, _, done, _ = env.step(still)
    running = ~done.numpy().astype(bool)
    assert running.any()
    np.testing.assert_allclose(env.goal_xy[running], pending[running])
    np.testing.assert_array_equal(env.stair_mode[running], stairs_tiles[running].astype(float))
    # The observation after the go carries the new goal direction and stair mode.
    assert not torch.equal(env.get_observations()["policy"][running], obs_before[running])


def test_reward_one_is_paid_in_the_last_window_after_the_go_and_the_episode_lasts_hold_plus_t():
    env = AscentoStairEnv(hold_config())
    still = torch.zeros((env.num_envs, 6))
    go_steps = int(round(0.1 / env.dt))
    length = go_steps + env.max_episode_length
    window_start = length - int(round(0.1 / env.dt))
    for step in range(1, length):
        _, _, done, _ = env.step(still)
        assert not done.any(), f"an env ended at step {step} of {length} (standing still)"
        paid = env.episode_sums["position"] > 0
        assert paid.any() == (step > window_start), f"reward #1 at step {step}"
    _, _, done, extras = env.step(still)
    assert done.all(), "every episode ends after hold + T"
    assert (extras["episodes"]["sums"]["position"] > 0).all()


def test_a_fraction_of_zero_draws_nothing_and_keeps_the_paper_episode():
    env = AscentoStairEnv(hold_config(fraction=0.0))
    assert (env.go_step == 0).all() and (env.episode_steps == env.max_episode_length).all()
    with pytest.raises(Exception, match="hold_then_go_fraction"):
        hold_config(fraction=1.5)


def test_eval_hold_first_runs_hold_plus_t_and_is_recorded_beside_the_paper_protocol(tmp_path):
    export_random_actor(tmp_path)
    result = run_protocol(tmp_path, trials=4, heights=(0.14,), include_other=False,
                          stair_modes=(True,), hold_first_s=0.5)
    assert result["hold_first_s"] == 0.5
    assert [c["hold_first_s"] for c in result["cells"]] == [0.5]
    with pytest.raises(ValueError, match="hold-first-s"):
        run_protocol(tmp_path, trials=4, heights=(0.14,), include_other=False, hold_first_s=-1.0)
    update_evaluation(tmp_path, {"cells": ["paper"], "trials": 4})
    update_evaluation(tmp_path, {"cells": ["hold"]}, key="hold_first")
    # Every variant's record survives the protocol's own record being written again.
    variants = ("spawn_yaw", "thigh_contact_continues", "disturbed", "disturbed_delay")
    for key in variants:
        update_evaluation(tmp_path, {"cells": [key]}, key=key)
    update_evaluation(tmp_path, {"cells": ["paper again"], "trials": 4})
    record = load_contract(tmp_path / "metadata.json").evaluation
    assert record["cells"] == ["paper again"] and record["hold_first"] == {"cells": ["hold"]}
    assert all(record[key] == {"cells": [key]} for key in variants)
    json.dumps(record)


def test_the_hold_can_keep_the_stair_mode_so_that_only_the_goal_changes():
    env = AscentoStairEnv(hold_config(), training=False)
    env.stair_mode_override = 1.0
    env.hold_first_s = 0.1
    env.hold_keeps_stair_mode = True
    env.reset()
    np.testing.assert_allclose(env.goal_xy, env.spawn_xy)
    assert (env.stair_mode == 1.0).all()
    env.hold_keeps_stair_mode = False
    env.reset()
    assert (env.stair_mode == 0.0).all() and (env.pending_stair_mode == 1.0).all()


def test_hold_outcomes_bin_the_trials_by_their_heading_at_the_go():
    from ascento_train.evaluate import hold_outcomes

    error = [0.05, 0.05, 0.2, 0.3, 0.4, 0.9, np.nan]
    drift = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, np.nan]
    success = [True, False, True, True, False, False, False]
    out = hold_outcomes(success, error, drift)
    assert out["held_to_go_trials"] == 6
    assert out["heading_error_at_go_p50_rad"] == pytest.approx(0.25)
    assert out["drift_at_go_p50_m"] == pytest.approx(0.035)
    assert out["heading_error_at_go_p90_rad"] == pytest.approx(0.65)
    assert [b["trials"] for b in out["success_by_heading_at_go"]] == [2, 1, 2, 1]
    assert [b["success_rate"] for b in out["success_by_heading_at_go"]] == [0.5, 1.0, 0.5, 0.0]
    assert out["success_by_heading_at_go"][-1]["hi_rad"] is None
    empty = hold_outcomes([False], [np.nan], [np.nan])
    assert empty["heading_error_at_go_p50_rad"] is None
    assert all(b["success_rate"] is None for b in empty["success_by_heading_at_go"])


def test_eval_hold_first_measures_the_heading_at_the_go_against_the_spawn_heading(tmp_path):
    export_random_actor(tmp_path)
    per_trial = []
    result = run_protocol(tmp_path, trials=6, heights=(0.14,), include_other=False,
                          stair_modes=(True,), hold_first_s=0.3, per_trial=per_trial)
    cell, table = per_trial[0]
    error, drift = np.asarray(table["heading_error_at_go_rad"]), np.asarray(table["drift_at_go_m"])
    up = np.isfinite(error)
    assert up.any() and cell["held_to_go_trials"] == int(up.sum())
    assert (error[up] >= 0).all() and (error[up] <= np.pi).all() and (drift[up] >= 0).all()
    # A random actor moves in 0.3 s: a measure that reads 0 everywhere measured nothing.
    assert drift[up].max() > 0.0 and error[up].max() > 0.0
    assert sum(b["trials"] for b in cell["success_by_heading_at_go"]) == int(up.sum())
    from ascento_train.evaluate import markdown_table
    assert "At the go, after the hold" in markdown_table(result)
    no_hold = run_protocol(tmp_path, trials=2, heights=(0.14,), include_other=False,
                           stair_modes=(True,))
    assert "success_by_heading_at_go" not in no_hold["cells"][0]
