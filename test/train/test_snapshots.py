"""Snapshots of a training run and ``ascento select``: every N-th iteration is kept, each one
is exported and evaluated, and the best is picked by the stated rule."""
import json

import pytest

from ascento_train.export import load_exported
from ascento_train.snapshots import find_snapshots, pick_best

from conftest import train_with_snapshots


def row(iteration, step_mean, other):
    return {"iteration": iteration, "step_mean": step_mean, "other_terrains": other}


def test_pick_best_takes_the_highest_step_mean_among_snapshots_good_on_other_terrains():
    rows = [row(100, 0.50, 0.97), row(200, 0.70, 0.90), row(300, 0.60, 0.96),
            row(400, 0.55, 0.99)]
    assert pick_best(rows, 0.95)["iteration"] == 300  # 200 is better on steps but < 95 % other
    assert pick_best(rows, 0.0)["iteration"] == 200
    assert pick_best(rows, 0.999) is None


def test_pick_best_passes_over_snapshots_that_spin():
    rows = [dict(row(100, 0.80, 0.97), spinning=1.0), dict(row(200, 0.40, 0.96), spinning=0.05),
            dict(row(300, 0.45, 0.96), spinning=0.2)]
    assert pick_best(rows, 0.95)["iteration"] == 100  # the default lets everything through
    assert pick_best(rows, 0.95, max_spinning=0.1)["iteration"] == 200
    assert pick_best(rows, 0.95, max_spinning=0.01) is None


def test_pick_best_holds_the_other_terrains_with_stair_mode_off_to_the_same_bar():
    rows = [dict(row(100, 0.80, 0.97), other_terrains_off=0.93),
            dict(row(200, 0.70, 0.96), other_terrains_off=0.95),
            dict(row(300, 0.75, 0.96), other_terrains_off=None)]  # read with stair mode on only
    assert pick_best(rows, 0.95)["iteration"] == 300
    assert pick_best(rows[:2], 0.95)["iteration"] == 200  # 100 is better on steps, 93 % off
    assert pick_best(rows[:2], 0.90)["iteration"] == 100


def test_pick_best_breaks_a_tie_towards_the_later_iteration_and_allows_unmeasured_other():
    assert pick_best([row(100, 0.5, None), row(200, 0.5, None)], 0.95)["iteration"] == 200


@pytest.fixture(scope="module")
def run_with_snapshots(tmp_path_factory):
    return train_with_snapshots(tmp_path_factory, max_iterations=3, snapshot_every=2)


def test_a_run_keeps_every_nth_iteration_and_select_finds_them_with_the_latest(run_with_snapshots):
    names = sorted(p.name for p in (run_with_snapshots / "snapshots").iterdir())
    assert names == ["checkpoint_000002.pt"]
    found = find_snapshots(run_with_snapshots)
    assert [i for i, _ in found] == [2, 3]  # the snapshot, then checkpoint.pt (iteration 3)
    assert found[-1][1].name == "checkpoint.pt"
    assert [i for i, _ in find_snapshots(run_with_snapshots, since=3)] == [3]


def test_select_evaluates_each_snapshot_and_exports_the_best(run_with_snapshots, tmp_path,
                                                            capsys):
    from ascento_core.cli import main

    best_dir = tmp_path / "best"
    code = main(["select", "--run-dir", str(run_with_snapshots), "--trials", "2",
                 "--heights", "0.14", "--no-other", "--export-best", str(best_dir), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert [r["iteration"] for r in out["rows"]] == [2, 3]
    assert all(set(r["steps"]) == {"14cm"} and r["other_terrains"] is None for r in out["rows"])
    assert out["best"] == pick_best(out["rows"], 0.95)
    _, contract = load_exported(best_dir)
    assert contract.training["iterations"] == out["best"]["iteration"]


def test_select_reads_under_another_contact_rule_or_disturbed_when_told_and_says_so(
        run_with_snapshots, capsys):
    from ascento_core.cli import main

    args = ["select", "--run-dir", str(run_with_snapshots), "--trials", "2", "--heights",
            "0.14", "--no-other", "--since", "3"]
    assert main(args + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["thigh_contact_ends_trial"] is True
    assert [r["thigh_contact_ends_trial"] for r in out["rows"]] == [True]
    assert out["disturbed"] == [] and out["rows"][0]["disturbed"] == []
    assert 0.0 <= out["rows"][0]["backed_off"] <= 1.0
    assert 0.0 <= out["rows"][0]["not_tried"] <= 1.0
    assert main(args + ["--json", "--thigh-contact-continues"]) == 0
    out = json.loads(capsys.readouterr().out)
    # The rule reached the evaluation itself, not only the summary.
    assert out["thigh_contact_ends_trial"] is False
    assert [r["thigh_contact_ends_trial"] for r in out["rows"]] == [False]
    assert main(args + ["--thigh-contact-continues"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "legged_gym's contact rule" in lines[-1] and "| backed off " in lines[0]
    assert "| not tried " in lines[0]
    assert main(args + ["--json", "--disturbed", "delay"]) == 0
    out = json.loads(capsys.readouterr().out)
    # What the evaluation itself applied, not only the command line's echo.
    assert out["disturbed"] == ["delay"] and out["rows"][0]["disturbed"] == ["delay"]
    assert main(args + ["--disturbed"]) == 0
    assert "disturbances: noise delay pushes" in capsys.readouterr().out.splitlines()[-1]


def test_select_reads_the_other_terrains_in_both_stair_modes_unless_told(run_with_snapshots,
                                                                         capsys):
    from ascento_core.cli import main

    args = ["select", "--run-dir", str(run_with_snapshots), "--trials", "2", "--heights",
            "0.14", "--since", "3", "--min-other", "0"]
    assert main(args + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (only,) = out["rows"]
    assert out["other_stair_mode_off"] is True
    assert only["stair_mode"] == [False, True]  # the off cell is the other terrains' only
    assert 0.0 <= only["other_terrains"] <= 1.0 and 0.0 <= only["other_terrains_off"] <= 1.0
    assert main(args) == 0
    assert "(off " in capsys.readouterr().out.splitlines()[0]
    assert main(args + ["--json", "--other-stair-mode-on-only"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["other_stair_mode_off"] is False
    assert out["rows"][0]["other_terrains_off"] is None
    assert out["rows"][0]["stair_mode"] == [True]
    assert main(args + ["--no-other", "--other-stair-mode-on-only"]) == 2
    assert "--other-stair-mode-on-only" in capsys.readouterr().err
