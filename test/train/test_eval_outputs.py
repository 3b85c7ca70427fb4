"""The evaluation protocol runs vectorized on an exported actor and writes the paper's table."""
import json

import numpy as np
import pytest

import ascento_train.evaluate as evaluate_module
from ascento_core.robot import load_robot
from ascento_train.env import TERMINATION_CAUSES
from ascento_train.curve import COLORS, render_lines, write_learning_curve
from ascento_train.evaluate import (approach_outcomes, goal_direction_outcomes,
                                     height_command_outcomes, markdown_table, near_miss_outcomes,
                                     rates_by_kind, run_protocol,
                                     step_outcomes, write_outputs, write_per_trial_csv)
from ascento_train.export import export_random_actor


def test_protocol_cells_and_outputs(tmp_path):
    export_random_actor(tmp_path)
    result = run_protocol(tmp_path, trials=6, heights=(0.14,), include_other=False)
    cells = result["cells"]
    assert [(c["terrain"], c["height_m"], c["stair_mode"]) for c in cells] == [
        ("single_step", 0.14, True), ("single_step", 0.14, False)]
    for c in cells:
        assert c["trials"] == 6 and 0.0 <= c["success_rate"] <= 1.0
        assert 0.0 <= c["reached_riser_rate"] <= 1.0 and c["max_base_rise_m_p50"] >= 0.0
        # Every fall has one cause; the shares add up to the fall rate.
        assert set(c["fall_causes"]) <= set(TERMINATION_CAUSES)
        assert sum(c["fall_causes"].values()) == pytest.approx(c["fall_rate"])
    assert result["low_base_support_reach_m"] == 0.25
    write_outputs(tmp_path, result, "random")
    assert json.loads((tmp_path / "eval.json").read_text())["cells"] == cells
    table = (tmp_path / "eval.md").read_text()
    assert "| bool on |" in table and "| bool off |" in table and "14 cm" in table
    assert "| 14 cm | on |" in table and "tried, not up (one wheel up at most)" in table
    assert all(0.0 <= c["backed_off_rate"] <= 1.0 and c["spawn_split_m"] == 0.65 for c in cells)
    assert "backed off > 30 cm (their success)" in table
    assert "did not try (of them short of the riser)" in table
    for c in cells:
        assert 0.0 <= c["not_tried_short_of_riser_rate"] <= c["not_tried_rate"] <= 1.0
        assert (c["success_rate"] + c["fall_rate"] + c["on_top_off_goal_rate"]
                + c["tried_not_up_rate"] + c["not_tried_rate"]) == pytest.approx(1.0)
    for c in cells:
        bins = c["by_height_command"]
        low_m, high_m = load_robot().height_command_range_m
        assert [b["low_m"] for b in bins] == pytest.approx(np.linspace(low_m, high_m, 5)[:-1])
        assert sum(b["trials"] for b in bins) == 6
    assert "Step trials by their height command" in table
    assert f"| {100 * low_m:.0f}-{100 * bins[0]['high_m']:.0f} cm |" in table
    assert "Falls by cause" in table and "| base contact | thigh contact | tilt |" in table
    assert all(c["yaw_rate_abs_p50_rad_s"] >= 0.0 and 0.0 <= c["spinning_rate"] <= 1.0
               for c in cells)
    assert "Turning in place" in table and "| 14 cm | on |" in table.split("Turning in place")[1]
    assert (tmp_path / "eval.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_markdown_marks_heights_above_training_and_lists_the_paper():
    cells = [{"terrain": "single_step", "height_m": h, "stair_mode": m, "trials": 10,
              "success_rate": 0.5} for h in (0.14, 0.26) for m in (True, False)]
    cells += [{"terrain": "other_terrains", "height_m": None, "stair_mode": m, "trials": 10,
               "success_rate": 1.0} for m in (True, False)]
    table = markdown_table({"cells": cells, "trials": 10, "success_radius_m": 0.2})
    assert "| 14 cm | *26 cm | other terrains |" in table
    assert "| bool on | 50.0 | 50.0 | 100.0 |" in table
    assert "87.6" in table
    # The paper's row has the table's columns: 14 and 26 cm, then other terrains.
    assert "| paper, bool on | 87.6 | 31.4 | 97.7 |" in table


def test_learning_curve_files(tmp_path):
    header = ("iteration,env_steps,wall_time_s,mean_reward_per_step,episode_position_sum,"
              "fall_fraction,episode_length_s,pos_bias_active,success_0_stairs,level_0_stairs")
    rows = [f"{i},{i * 100},{i * 2.0},0.1,1.0,{1 - i / 30},5.0,1,{i / 30},{i % 3}" for i in range(1, 31)]
    (tmp_path / "progress.csv").write_text(header + "\n" + "\n".join(rows) + "\n")
    info = write_learning_curve(tmp_path / "progress.csv", tmp_path, every=10)
    lines = (tmp_path / "training_curve.csv").read_text().strip().splitlines()
    assert lines[0].startswith("iteration,env_steps,wall_time_s")
    assert [l.split(",")[0] for l in lines[1:]] == ["1", "11", "21", "30"]
    assert info["iterations"] == 30
    assert (tmp_path / "training_curve.png").read_bytes()[:4] == b"\x89PNG"
    assert np.isclose(float(lines[-1].split(",")[-2]), 1.0)


def test_learning_curve_leaves_a_gap_where_an_iteration_logged_nothing():
    x = np.arange(6, dtype=np.float64)
    img = render_lines(x, [np.array([0.5, 0.5, np.nan, 0.5, 0.5, 0.5])], width=200, height=100)
    rows, cols = np.nonzero(np.all(img == np.array(COLORS[0], dtype=np.uint8), axis=-1))
    assert rows.size > 0
    assert rows.min() == rows.max()  # flat at 0.5: no segment dives to 0 at the NaN
    assert np.setdiff1d(np.arange(cols.min(), cols.max() + 1), cols).size > 0  # the gap


def export_actor_trained_with(policy_dir, *overlays):
    """A random actor whose metadata records a training config with these overlays."""
    from ascento_core.paths import config_file
    from ascento_train.config import load_train_config

    export_random_actor(policy_dir)
    trained = load_train_config(overlays=[config_file("ascento_train", o) for o in overlays])
    metadata = json.loads((policy_dir / "metadata.json").read_text())
    metadata["training"] = {**(metadata.get("training") or {}), "config": trained.to_dict()}
    (policy_dir / "metadata.json").write_text(json.dumps(metadata))
    return trained


def test_protocol_runs_an_actor_trained_with_column_weights(tmp_path):
    # Regression: the recorded training config's six column weights met the cell's one column.
    # Its column floor (stairs_high_column.yaml) must not lift the cell's rows either.
    trained = export_actor_trained_with(tmp_path, "phase2_low_entropy.yaml", "stairs_focus.yaml",
                                        "stairs_high_column.yaml")
    assert trained.terrain.column_env_weights and trained.terrain.column_min_levels
    result = run_protocol(tmp_path, trials=4, heights=(0.14,), include_other=False)
    assert [c["trials"] for c in result["cells"]] == [4, 4]


def test_an_actor_trained_without_stair_mode_is_evaluated_with_it_off_only(tmp_path):
    # Ablation "no bool": stair_mode was always 0 in training, so an "on" cell would feed a
    # value its network never saw; the protocol runs its off cells and says so.
    export_actor_trained_with(tmp_path, "ablation_no_bool.yaml")
    result = run_protocol(tmp_path, trials=4, heights=(0.14,), include_other=False)
    assert [c["stair_mode"] for c in result["cells"]] == [False]
    assert "ablation no_bool" in result["stair_mode_note"]
    table = markdown_table(result, "no_bool")
    assert "| bool on | - | - |" in table and "compare its bool off row" in table
    assert "| paper, no bool (ablation) | 87.9 | 62.5 |" in table
    assert result["ablations"] == ["no_bool"]
    assert "no privileged info" not in table
    # A normally trained actor keeps both modes and no note.
    export_random_actor(tmp_path / "plain")
    plain = run_protocol(tmp_path / "plain", trials=4, heights=(0.14,), include_other=False)
    assert [c["stair_mode"] for c in plain["cells"]] == [True, False]
    assert plain["stair_mode_note"] is None and plain["ablations"] == []
    assert "no bool (ablation)" not in markdown_table(plain, "plain")


def test_an_actor_trained_without_privileged_critic_gets_the_papers_ablation_row(tmp_path):
    # Ablation "no privileged info" changes only the critic: both stair modes are evaluated,
    # and the table carries the paper's row for that ablation (0 % on every step).
    export_actor_trained_with(tmp_path, "ablation_no_privileged.yaml")
    result = run_protocol(tmp_path, trials=4, heights=(0.14, 0.18), include_other=False)
    assert [c["stair_mode"] for c in result["cells"]] == [True, True, False, False]
    assert result["stair_mode_note"] is None and result["ablations"] == ["no_privileged"]
    table = markdown_table(result, "no_privileged")
    assert "| paper, no privileged info (ablation) | 0.0 | 0.0 | 80.2 |" in table
    assert "no bool (ablation)" not in table
    with pytest.raises(ValueError, match="'no_wheels' has no row"):
        markdown_table({**result, "ablations": ["no_wheels"]})


def test_step_outcomes_classify_hand_built_trials():
    h = 0.14
    success = np.array([True, False, False, False, False, False, False, False])
    fell = np.array([False, True, False, False, False, False, False, False])
    # Trial 4 never came near the riser; trial 5 stood at it; trial 6 rose exactly h / 3.
    advance = np.array([0.5, 0.0, 0.3, 0.1, -0.6, -0.1, 0.0, -0.3])
    max_rise = np.array([0.15, 0.05, 0.14, 0.08, 0.0, 0.03, h / 3, 0.01])
    # Trial 2 on top, trial 3 came back down.
    last_rise = np.array([0.14, 0.0, 0.12, 0.0, 0.0, 0.02, 0.0, 0.0])
    got = step_outcomes(success, fell, advance, max_rise, last_rise, h)
    assert got["reached_riser_rate"] == 6 / 8
    assert got["on_top_off_goal_rate"] == 1 / 8  # trial 2
    assert got["tried_not_up_rate"] == 1 / 8  # trial 3: rose 8 cm > h / 3, ended low
    # Trials 4-7: standing, below the top, never more than a third up (the fall, trial 1, is
    # not one of them); 4 and 7 were never within 0.25 m of the riser.
    assert got["not_tried_rate"] == 4 / 8
    assert got["not_tried_short_of_riser_rate"] == 2 / 8
    assert got["max_base_rise_m_p50"] == pytest.approx((h / 3 + 0.05) / 2)  # 4th and 5th of 8
    # The shares of a step cell's trials add up: success, fell, on top, tried, not tried.
    parts = (success.mean() + fell.mean() + got["on_top_off_goal_rate"]
             + got["tried_not_up_rate"] + got["not_tried_rate"])
    assert parts == pytest.approx(1.0)


def test_other_terrains_rates_by_kind_and_their_table():
    kinds = ["slope", "slope", "pyramid", "pyramid", "pyramid", "obstacles"]
    success = np.array([True, False, True, True, False, True])
    fell = np.array([False, True, False, False, False, False])
    rates = rates_by_kind(kinds, success, fell)
    assert rates["success_by_kind"] == {"obstacles": 1.0, "pyramid": 2 / 3, "slope": 0.5}
    assert rates["fall_by_kind"] == {"obstacles": 0.0, "pyramid": 0.0, "slope": 0.5}
    assert rates["trials_by_kind"] == {"obstacles": 1, "pyramid": 3, "slope": 2}
    cell = {"terrain": "other_terrains", "height_m": None, "stair_mode": True, "trials": 6,
            "success_rate": float(success.mean()), **rates}
    table = markdown_table({"cells": [cell], "trials": 6, "success_radius_m": 0.2})
    assert "| stair mode | obstacles | pyramid | slope |" in table
    assert "| on | 100.0 / 0.0 | 66.7 / 0.0 | 50.0 / 50.0 |" in table


def test_other_terrains_cell_reports_every_kind_it_ran(tmp_path, monkeypatch):
    export_random_actor(tmp_path)
    tables, seen = [], {}
    real = evaluate_module.near_miss_outcomes

    def spy(final, fell, bearing, radius, near_miss_max_m=0.6, **kwargs):
        seen.update(final_distance_m=final, fell=fell, **kwargs)
        return real(final, fell, bearing, radius, near_miss_max_m, **kwargs)

    monkeypatch.setattr(evaluate_module, "near_miss_outcomes", spy)
    result = run_protocol(tmp_path, trials=48, heights=(), include_other=True, stair_modes=(True,),
                          per_trial=tables)
    (cell,) = result["cells"]
    # 4 kinds x 12 levels, one trial per tile.
    assert cell["trials_by_kind"] == {"obstacles": 12, "pyramid": 12, "rough_pyramid": 12, "slope": 12}
    for key, total in (("success_by_kind", "success_rate"), ("fall_by_kind", "fall_rate")):
        weighted = sum(cell[key][k] * n for k, n in cell["trials_by_kind"].items()) / cell["trials"]
        assert weighted == pytest.approx(cell[total])
    assert 0.0 <= cell["near_miss_rate"] <= 1.0 - cell["success_rate"] - cell["fall_rate"] + 1e-9
    if cell["near_miss_rate"] > 0:
        assert 0.0 <= cell["near_miss_bearing_error_p50_rad"] <= np.pi
    # The protocol hands the near-miss summary the same per-trial arrays it records.
    ((_, per_trial),) = tables
    for key in ("last_second_path_m", "final_heading_error_rad", "final_distance_m", "fell"):
        assert np.array_equal(np.asarray(seen[key]), np.asarray(per_trial[key]), equal_nan=key != "fell"), key


def test_near_misses_are_upright_trials_that_stopped_short_and_their_bearing():
    final = np.array([0.1, 0.3, 0.5, 0.59, 0.7, np.inf, 0.25])
    fell = np.array([False, False, False, False, False, True, False])
    bearing = np.array([0.0, -1.6, 1.4, 3.0, 0.1, 0.0, -0.2])
    got = near_miss_outcomes(final, fell, bearing, 0.2)
    assert got["near_miss_rate"] == pytest.approx(4 / 7)
    assert got["near_miss_bearing_error_p50_rad"] == pytest.approx(1.5)  # of 1.6, 1.4, 3.0, 0.2
    assert near_miss_outcomes(final[:1], fell[:1], bearing[:1], 0.2) == {
        "near_miss_rate": 0.0, "near_miss_bearing_error_p50_rad": None, "near_miss_band_m": [0.2, 0.6]}
    cell = {"terrain": "other_terrains", "height_m": None, "stair_mode": False, "trials": 7,
            "success_rate": 1 / 7, **rates_by_kind(["slope"] * 7, final < 0.2, fell), **got}
    table = markdown_table({"cells": [cell], "trials": 7, "success_radius_m": 0.2})
    assert "| off | 57.1 | 1.50 | - | - | - |" in table  # no path or heading given: dashes
    assert "20-60 cm from the goal" in table
    wider = {**cell, **near_miss_outcomes(final, fell, bearing, 0.3, near_miss_max_m=0.8)}
    assert "30-80 cm from the goal" in markdown_table({"cells": [wider], "trials": 7, "success_radius_m": 0.3})


def test_near_misses_tell_circling_from_parking_and_the_successes_heading_hold():
    final = np.array([0.1, 0.3, 0.5, 0.05, np.inf, 0.25, 0.15])
    fell = np.array([False, False, False, False, True, False, False])
    bearing = np.zeros(7)
    path = np.array([0.02, 0.30, 0.20, 0.06, 0.9, 0.0, 0.04])  # trial 4 fell: in neither median
    heading = np.array([-1.0, 3.0, 3.0, 0.2, 3.0, 3.0, 0.6])
    got = near_miss_outcomes(final, fell, bearing, 0.2, last_second_path_m=path,
                             final_heading_error_rad=heading)
    assert got["near_miss_last_second_path_p50_m"] == pytest.approx(0.20)  # of 0.30, 0.20, 0.0
    assert got["success_last_second_path_p50_m"] == pytest.approx(0.04)  # of 0.02, 0.06, 0.04
    assert got["success_heading_error_p50_rad"] == pytest.approx(0.6)  # |-1.0|, 0.2, 0.6
    cell = {"terrain": "other_terrains", "height_m": None, "stair_mode": True, "trials": 7,
            "success_rate": 3 / 7, **rates_by_kind(["slope"] * 7, final < 0.2, fell), **got}
    table = markdown_table({"cells": [cell], "trials": 7, "success_radius_m": 0.2})
    assert "| on | 42.9 | 0.00 | 0.20 | 0.04 | 0.60 |" in table
    nobody = near_miss_outcomes(final[4:5], fell[4:5], bearing[4:5], 0.2,
                                last_second_path_m=path[4:5], final_heading_error_rad=heading[4:5])
    assert nobody["near_miss_last_second_path_p50_m"] is None
    assert nobody["success_heading_error_p50_rad"] is None


def test_approach_outcomes_count_run_ups_and_split_the_spawn_range():
    success = np.array([True, False, True, False])
    retreat = np.array([0.0, 0.8, 0.5, 0.1])  # trials 1 and 2 backed off for another run-up
    spawn = np.array([0.4, 0.9, 0.95, 0.5])
    got = approach_outcomes(success, retreat, spawn, (0.3, 1.0))
    assert got["backed_off_rate"] == 0.5 and got["backed_off_success_rate"] == 0.5
    assert got["near_spawn_success_rate"] == 0.5 and got["far_spawn_success_rate"] == 0.5
    assert got["spawn_split_m"] == 0.65
    none_backed = approach_outcomes(success, np.zeros(4), spawn, (0.3, 1.0))
    assert none_backed["backed_off_rate"] == 0.0 and none_backed["backed_off_success_rate"] is None


def test_goal_direction_outcomes_bin_by_the_spawn_bearing_and_track_the_far_goals():
    bearing = np.array([0.1, -0.7, 0.9, -2.0, 3.0, -2.5])  # ahead, ahead, beside x2, behind x2
    distance = np.array([0.8, 0.3, 0.9, 0.6, 1.0, 0.2])
    success = np.array([True, False, True, True, False, True])
    fell = np.array([False, True, False, False, False, False])
    left = np.array([[0.5, 0.1], [0.2, np.nan], [0.6, 0.2], [0.4, 0.0], [0.9, 0.5], [0.1, 0.1]])
    got = goal_direction_outcomes(bearing, distance, success, fell, left)
    assert got["by_goal_direction"] == {
        "ahead": {"trials": 2, "success_rate": 0.5, "fall_rate": 0.5},
        "beside": {"trials": 2, "success_rate": 1.0, "fall_rate": 0.0},
        "behind": {"trials": 2, "success_rate": 0.5, "fall_rate": 0.0}}
    # Far goals (>= 0.5 m): trials 0, 2, 3, 4.
    assert got["far_goal_trials"] == 4
    assert got["far_goal_distance_left_p50_m"] == pytest.approx([0.55, 0.15])
    cell = {"terrain": "other_terrains", "height_m": None, "stair_mode": True, "trials": 6,
            "success_rate": 4 / 6, **rates_by_kind(["slope"] * 6, success, fell), **got}
    table = markdown_table({"cells": [cell], "trials": 6, "success_radius_m": 0.2})
    assert "| on | 50.0 / 50.0 (2) | 100.0 / 0.0 (2) | 50.0 / 0.0 (2) | 55, 15 |" in table
    # A bin nobody fell in says so; an empty bin is a dash, not a rate.
    empty = goal_direction_outcomes(bearing[:2], distance[:2], success[:2], fell[:2], left[:2])
    assert empty["by_goal_direction"]["behind"] == {"trials": 0, "success_rate": None,
                                                    "fall_rate": None}


def test_height_command_outcomes_bin_trials_over_the_command_range():
    success = np.array([True, False, True, True, False, False])
    touched = np.array([False, True, False, True, True, False])
    # Bins of 0.30-0.35, ..., 0.45-0.50 m; the range's upper edge falls in the last bin.
    command = np.array([0.30, 0.34, 0.36, 0.49, 0.50, 0.351])
    rows = height_command_outcomes(success, touched, command, (0.30, 0.50))["by_height_command"]
    assert [r["trials"] for r in rows] == [2, 2, 0, 2]
    assert rows[0]["success_rate"] == 0.5 and rows[0]["thigh_touched_rate"] == 0.5
    assert rows[1]["success_rate"] == 0.5 and rows[1]["thigh_touched_rate"] == 0.0
    assert rows[2]["success_rate"] is None and rows[2]["thigh_touched_rate"] is None
    assert rows[3]["success_rate"] == 0.5 and rows[3]["thigh_touched_rate"] == 1.0
    assert rows[3]["high_m"] == pytest.approx(0.50)


def test_per_trial_rows_cover_every_trial_of_every_cell(tmp_path):
    # The shipped default actor, so that trials stay upright and run their 6 s (a random actor
    # falls within a second and would leave the per-second columns empty).
    from ascento_bringup.actors import default_actor
    from ascento_core.paths import models_dir

    per_trial = []
    result = run_protocol(default_actor(models_dir() / "actors").folder, trials=12,
                          heights=(0.14,), include_other=True, stair_modes=(False,),
                          per_trial=per_trial)
    assert [cell for cell, _ in per_trial] == result["cells"]
    assert all("per_trial" not in c for c in result["cells"])
    step_table, other_table = per_trial[0][1], per_trial[1][1]
    for table in (step_table, other_table):
        assert all(len(v) == 12 for v in table.values())
        assert np.all(np.asarray(table["start_goal_distance_m"]) > 0.0)
        assert np.all(np.asarray(table["path_length_m"]) >= np.asarray(table["last_second_path_m"]) - 1e-12)
        assert np.all(np.abs(np.asarray(table["final_heading_error_rad"])) <= np.pi + 1e-9)
    assert sorted(set(other_table["kind"])) <= ["obstacles", "pyramid", "rough_pyramid", "slope"]
    # The height command is drawn per trial over the robot model's range.
    for table in (step_table, other_table):
        command = np.asarray(table["height_command_m"])
        low_m, high_m = load_robot().height_command_range_m
        assert np.all((command >= low_m) & (command <= high_m)) and np.ptp(command) > 0.0
    # Trials that ran their 6 s have every per-second sample, and between the 5 s sample and
    # the end the distance changed by at most the last second's path (plus the final step).
    ran = ~np.asarray(other_table["fell"])
    assert ran.sum() >= 6
    left_5s = np.asarray(other_table["distance_at_5s_m"])[ran]
    for t in range(1, 6):
        assert np.all(np.isfinite(np.asarray(other_table[f"distance_at_{t}s_m"])[ran]))
    final = np.asarray(other_table["final_distance_m"])[ran]
    assert np.all(np.abs(final - left_5s) <= np.asarray(other_table["last_second_path_m"])[ran] + 0.05)
    # The goal moved no closer than the path allows: distance left >= start distance - path.
    start = np.asarray(other_table["start_goal_distance_m"])[ran]
    assert np.all(left_5s >= start - np.asarray(other_table["path_length_m"])[ran] - 1e-6)
    path = tmp_path / "trials.csv"
    assert write_per_trial_csv(path, per_trial) == 24
    lines = path.read_text().splitlines()
    assert lines[0].startswith("terrain,height_m,stair_mode,trial,kind,level,start_goal_distance_m")
    assert len(lines) == 25 and lines[1].startswith("single_step,0.14,0,0,step,")
    assert lines[13].startswith("other_terrains,,0,0,")


def test_eval_command_writes_the_per_trial_csv_and_refuses_a_missing_folder(tmp_path, capsys):
    import argparse

    from ascento_train import evaluate

    export_random_actor(tmp_path)
    parser = argparse.ArgumentParser()
    evaluate.add_parser(parser.add_subparsers())
    missing = tmp_path / "no_such_folder" / "trials.csv"
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--trials", "3", "--heights",
                              "0.14", "--no-other", "--no-write", "--json", "--per-trial",
                              str(missing)])
    assert args.func(args) == 2
    assert "--per-trial" in capsys.readouterr().err
    good = tmp_path / "trials.csv"
    args.per_trial = good
    assert args.func(args) == 0
    # Two cells (stair mode on, off) of 3 trials; the printed JSON has no per-trial values.
    assert len(good.read_text().splitlines()) == 1 + 6
    out = json.loads(capsys.readouterr().out)
    assert all("per_trial" not in c for c in out["cells"])


def test_thigh_contact_rule_is_the_protocols_unless_told_and_touches_are_counted(tmp_path, capsys):
    import argparse

    from ascento_train import evaluate

    export_random_actor(tmp_path)
    strict = run_protocol(tmp_path, trials=6, heights=(0.14,), include_other=False,
                          stair_modes=(False,))
    loose = run_protocol(tmp_path, trials=6, heights=(0.14,), include_other=False,
                         stair_modes=(False,), thigh_contact_ends_trial=False)
    assert strict["thigh_contact_ends_trial"] is True and loose["thigh_contact_ends_trial"] is False
    for result in (strict, loose):
        for c in result["cells"]:
            assert 0.0 <= c["thigh_touched_rate"] <= 1.0
    assert "thigh_contact" not in loose["cells"][0]["fall_causes"]
    # A random actor falls at once; under the protocol's rule a touching thigh is a fall.
    assert strict["cells"][0]["fall_causes"].get("thigh_contact", 0.0) <= \
        strict["cells"][0]["thigh_touched_rate"]
    assert "legged_gym's standard rule" in markdown_table(loose)
    assert "the protocol's rule" in markdown_table(strict)
    parser = argparse.ArgumentParser()
    evaluate.add_parser(parser.add_subparsers())
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--trials", "2",
                              "--thigh-contact-continues", "--hold-first-s", "1"])
    assert args.func(args) == 2
    assert "--hold-first-s and --thigh-contact-continues" in capsys.readouterr().err
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--trials", "2", "--heights",
                              "0.14", "--no-other", "--thigh-contact-continues", "--record"])
    assert args.func(args) == 0
    assert (tmp_path / "eval_thigh_continues.md").exists() and not (tmp_path / "eval.md").exists()


def test_disturbed_protocol_applies_the_named_disturbances_and_says_so(tmp_path, capsys):
    import argparse

    from ascento_bringup.actors import default_actor
    from ascento_core.paths import models_dir
    from ascento_train import evaluate
    from ascento_train.config import load_train_config

    # The shipped actor stays up for seconds, so the pushes (every 3 s) come.
    actor = default_actor(models_dir() / "actors").folder
    kwargs = dict(trials=6, heights=(0.14,), include_other=False, stair_modes=(True,), seed=3)
    clean_trials, pushed_trials, noisy_trials = [], [], []
    clean = run_protocol(actor, per_trial=clean_trials, **kwargs)
    pushed = run_protocol(actor, per_trial=pushed_trials, disturbed=("pushes",), **kwargs)
    noisy = run_protocol(actor, per_trial=noisy_trials, disturbed=("delay", "noise"), **kwargs)
    assert clean["disturbances"] is None and clean["cells"][0]["disturbed"] == []
    assert "pushes_per_trial" not in clean["cells"][0]
    rz = load_train_config().randomization
    assert pushed["disturbances"] == {"applied": ["pushes"],
                                      "push_max_speed_m_s": rz.push_max_speed_m_s,
                                      "push_interval_s": rz.push_interval_s}
    assert pushed["cells"][0]["pushes_per_trial"] > 0.0
    # Names come back in DISTURBANCES' order whatever order they were given in.
    assert noisy["disturbances"]["applied"] == ["noise", "delay"]
    assert noisy["disturbances"]["delay_probability"] == rz.delay_probability
    # Same seed, same spawns: what differs is the disturbance.
    path = {name: np.asarray(t[0][1]["path_length_m"])
            for name, t in (("clean", clean_trials), ("pushed", pushed_trials),
                            ("noisy", noisy_trials))}
    assert not np.allclose(path["clean"], path["pushed"])
    assert not np.allclose(path["clean"], path["noisy"])
    assert "Disturbed (`--disturbed noise delay`" in markdown_table(noisy)
    assert "Disturbed" not in markdown_table(clean)
    assert noisy["cells"][0]["disturbed"] == ["noise", "delay"]
    with pytest.raises(ValueError, match="wind"):
        run_protocol(actor, disturbed=("wind",), **kwargs)
    # The command line: no names = all three, own files and record key, one variant at a time.
    parser = argparse.ArgumentParser()
    evaluate.add_parser(parser.add_subparsers())
    export_random_actor(tmp_path)
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--trials", "2", "--heights",
                              "0.14", "--no-other", "--disturbed", "--record"])
    assert args.func(args) == 0
    written = json.loads((tmp_path / "eval_disturbed.json").read_text())
    assert written["disturbances"]["applied"] == ["noise", "delay", "pushes"]
    record = json.loads((tmp_path / "metadata.json").read_text())["evaluation"]["disturbed"]
    assert record["disturbances"]["applied"] == ["noise", "delay", "pushes"]
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--trials", "2", "--heights",
                              "0.14", "--no-other", "--disturbed", "delay"])
    assert args.func(args) == 0 and (tmp_path / "eval_disturbed_delay.md").exists()
    capsys.readouterr()
    args = parser.parse_args(["eval", "--policy", str(tmp_path), "--trials", "2",
                              "--disturbed", "--thigh-contact-continues"])
    assert args.func(args) == 2 and "one at a time" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parser.parse_args(["eval", "--policy", str(tmp_path), "--disturbed", "wind"])
