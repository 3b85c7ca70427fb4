"""Turn in place: hold-position episodes with a goal heading away from the spawn heading
(task.hold_heading_error_rad), and the eval's --turn-in-place probe of what the yaw stick alone
does."""
import json

import numpy as np
import pytest

from ascento_core.contract import load_contract
from ascento_core.math3d import wrap_angle, yaw_from_quat
from ascento_core.observation import term_slices
from ascento_train.env import AscentoStairEnv
from ascento_train.evaluate import (TURNED_RADIUS_RAD, add_parser, run_protocol,
                                    run_turn_in_place, turn_in_place_outcomes)
from ascento_train.export import export_random_actor, update_evaluation

from conftest import small_config


def hold_config(heading_error_rad):
    return small_config(task={"hold_position_fraction": 1.0,
                              "hold_heading_error_rad": list(heading_error_rad)},
                        randomization={"observation_noise_level": 0.0},
                        ppo={"num_envs": 64})


def test_hold_episodes_get_a_goal_heading_of_the_drawn_magnitude_either_sign_at_the_spawn():
    env = AscentoStairEnv(hold_config([0.5, 0.5]))
    np.testing.assert_allclose(env.goal_xy, env.spawn_xy)
    spawn_yaw = yaw_from_quat(env.physics.qpos[:, 3:7])
    offset = wrap_angle(env.goal_yaw - spawn_yaw)
    np.testing.assert_allclose(np.abs(offset), 0.5, atol=1e-9)
    assert (offset > 0).any() and (offset < 0).any(), "both turning directions are drawn"
    # The actor sees it as its heading error (scale 1), the goal direction as (0, 0).
    policy = env.get_observations()["policy"].numpy()
    s = term_slices()
    np.testing.assert_allclose(policy[:, s["heading_error"]][:, 0], offset, atol=1e-5)
    np.testing.assert_allclose(policy[:, s["goal_direction"]], 0.0, atol=1e-6)


def test_the_default_keeps_the_spawn_heading_and_a_range_draws_within_it():
    env = AscentoStairEnv(hold_config([0.0, 0.0]))
    np.testing.assert_allclose(wrap_angle(env.goal_yaw - yaw_from_quat(env.physics.qpos[:, 3:7])),
                               0.0, atol=1e-12)
    env = AscentoStairEnv(hold_config([0.2, 0.8]))
    magnitude = np.abs(wrap_angle(env.goal_yaw - yaw_from_quat(env.physics.qpos[:, 3:7])))
    assert magnitude.min() >= 0.2 - 1e-9 and magnitude.max() <= 0.8 + 1e-9
    assert magnitude.max() - magnitude.min() > 0.1, "a range, not one value"


@pytest.mark.parametrize("bad", [[0.8, 0.2], [-0.1, 0.5], [0.0, 4.0], [0.5]])
def test_a_bad_range_fails_at_startup_naming_the_key(bad):
    with pytest.raises(Exception, match="hold_heading_error_rad"):
        hold_config(bad)


def test_turn_outcomes_of_hand_built_trials():
    nan = np.nan
    final = np.array([0.15, 0.30, np.inf, 0.10])
    fell = np.array([False, False, True, False])
    heading = np.array([0.1, -0.05, 0.0, -0.6])
    # Distance from the spawn at 1-5 s; the fall ended after 2 s.
    seconds = np.array([[0.0, 0.02, 0.04, 0.05, 0.05],
                        [0.1, 0.2, 0.5, 0.4, 0.35],
                        [0.1, 0.9, nan, nan, nan],
                        [0.0, 0.0, 0.0, 0.05, 0.12]])
    out = turn_in_place_outcomes(0.8, final, fell, heading, seconds, 0.2)
    assert out["trials"] == 4 and out["heading_error_rad"] == 0.8
    assert out["stayed_rate"] == 0.5           # trials 0 and 3
    assert out["turned_rate"] == 0.5           # trials 0 and 1 (< 0.2 rad); the fall never counts
    assert out["fall_rate"] == 0.25
    assert out["final_heading_error_abs_p50_rad"] == pytest.approx(0.1)
    assert out["final_heading_error_abs_p90_rad"] == pytest.approx(np.percentile([0.1, 0.05, 0.6], 90))
    # Farthest from the spawn: 0.15 (at the end), 0.5, 0.9 (the fall, while upright), 0.12.
    assert out["drift_p50_m"] == pytest.approx(np.median([0.15, 0.5, 0.9, 0.12]))
    assert out["drift_p90_m"] == pytest.approx(np.percentile([0.15, 0.5, 0.9, 0.12], 90))
    assert TURNED_RADIUS_RAD == 0.2


def test_the_probe_runs_each_heading_error_with_stair_mode_off_and_on(tmp_path):
    export_random_actor(tmp_path)
    result = run_turn_in_place(tmp_path, [0.4, 0.8], trials=6)
    cells = result["turn_in_place"]
    assert [(c["heading_error_rad"], c["stair_mode"]) for c in cells] == [
        (0.4, False), (0.8, False), (0.4, True), (0.8, True)]
    for c in cells:
        assert c["trials"] == 6
        assert 0.0 <= c["stayed_rate"] <= 1.0 and 0.0 <= c["fall_rate"] <= 1.0
    with pytest.raises(ValueError, match="turn-in-place"):
        run_turn_in_place(tmp_path, [-0.2], trials=2)


def test_eval_command_writes_and_records_the_probe_and_the_protocol_keeps_it(tmp_path, capsys):
    import argparse

    export_random_actor(tmp_path)
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--turn-in-place", "0.8",
                              "--trials", "3", "--record", "--json"])
    assert args.func(args) == 0
    printed = json.loads(capsys.readouterr().out)
    assert [c["heading_error_rad"] for c in printed["turn_in_place"]] == [0.8, 0.8]
    assert "| 0.8 | off |" in (tmp_path / "eval_turn.md").read_text()
    assert json.loads((tmp_path / "eval_turn.json").read_text())["trials"] == 3
    recorded = load_contract(tmp_path / "metadata.json").evaluation["turn_in_place"]
    assert recorded["trials"] == 3 and len(recorded["cells"]) == 2
    # Recording the paper's protocol afterwards keeps the probe's record.
    result = run_protocol(tmp_path, trials=2, heights=(0.14,), include_other=False,
                          stair_modes=(True,))
    update_evaluation(tmp_path, {"cells": result["cells"], "trials": 2, "seed": 1})
    assert "turn_in_place" in load_contract(tmp_path / "metadata.json").evaluation
    bad = parser.parse_args(["eval", "--policy", str(tmp_path), "--turn-in-place", "0.8",
                             "--hold-first-s", "1"])
    assert bad.func(bad) == 2
    for extra in (["--heights", "0.14"], ["--no-other"], ["--per-trial", str(tmp_path / "t.csv")]):
        bad = parser.parse_args(["eval", "--policy", str(tmp_path), "--turn-in-place", "0.8",
                                 *extra])
        assert bad.func(bad) == 2, extra
        assert extra[0] in capsys.readouterr().err


def test_the_probe_measures_falls_with_the_low_base_reach_it_is_given(tmp_path):
    export_random_actor(tmp_path)
    assert run_turn_in_place(tmp_path, [0.4], trials=2, stair_modes=(False,),
                             low_base_support_reach_m=0.0)["low_base_support_reach_m"] == 0.0
    assert run_turn_in_place(tmp_path, [0.4], trials=2,
                             stair_modes=(False,))["low_base_support_reach_m"] > 0.0
