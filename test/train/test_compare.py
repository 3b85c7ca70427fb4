"""``ascento compare``: two learning curves aligned at iterations since their forks, means per
bin by hand, refusal of a fork outside the log, and the written table/CSV/PNG."""
import csv

import numpy as np
import pytest

from ascento_train.compare import CompareError, compare, curve_since_fork, run

HEADER = ["iteration", "env_steps", "wall_time_s", "fall_fraction", "success_0_stairs",
          "success_1_stairs", "success_2_slope", "level_0_stairs", "level_1_stairs",
          "level_2_slope"]


def write_progress(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        for r in rows:
            w.writerow(["nan" if (isinstance(v, float) and np.isnan(v)) else v for v in r])
    return path


def row(iteration, steps_per_iteration, stairs0, stairs1, slope, level0, level1, fall=0.2):
    return [iteration, iteration * steps_per_iteration, iteration * 2.0, fall, stairs0, stairs1,
            slope, level0, level1, 5.0]


@pytest.fixture
def reference(tmp_path):
    # Logged every 2nd iteration from 100 to 110; the fork is at 103 (not a logged row).
    return write_progress(tmp_path / "reference.csv", [
        row(100, 10, 0.0, 0.0, 0.9, 0.0, 0.0),
        row(102, 10, 0.1, 0.3, 0.9, 1.0, 1.0),
        row(104, 10, 0.2, 0.4, 0.8, 1.0, 2.0),
        row(106, 10, 0.4, 0.6, 0.7, 2.0, 2.0, fall=0.4),
        row(108, 10, 0.5, float("nan"), 0.6, 3.0, 3.0),
        row(110, 10, 0.6, 0.8, 0.5, 3.0, 4.0)])


@pytest.fixture
def candidate(tmp_path):
    # A resumed run's progress.csv: every iteration from 51 to 56, forked from 50.
    return write_progress(tmp_path / "candidate.csv", [
        row(50 + k, 7, 0.1 * k, 0.1 * k, 1.0, float(k), float(k)) for k in range(1, 7)])


def test_bins_are_means_over_iterations_since_each_fork(reference, candidate):
    ref = curve_since_fork(reference, 103)
    cand = curve_since_fork(candidate, 50)
    assert list(ref.iterations_since_fork) == [1, 3, 5, 7]
    # env steps counted from the last logged row at or before the fork (102 -> 1020)
    assert list(ref.env_steps_since_fork) == [20, 40, 60, 80]
    rows = compare(ref, cand, every=3)
    # the candidate ends 6 iterations after its fork, the reference 7: two rows of 3
    assert [r["iterations_since_fork"] for r in rows] == [3, 6]
    first, second = rows
    # reference offsets 1 and 3 (iterations 104, 106): stairs success mean of (0.3, 0.5)
    assert first["reference_stairs_success"] == pytest.approx(0.4)
    assert first["reference_stairs_level"] == pytest.approx((1.5 + 2.0) / 2)
    assert first["reference_other_success"] == pytest.approx(0.75)
    assert first["reference_fall_fraction"] == pytest.approx(0.3)
    assert first["reference_env_steps_since_fork"] == 40
    # reference offset 5 (iteration 108): the NaN stairs column is left out, not read as 0
    assert second["reference_stairs_success"] == pytest.approx(0.5)
    # candidate offsets 1-3 then 4-6
    assert first["candidate_stairs_success"] == pytest.approx(0.2)
    assert second["candidate_stairs_level"] == pytest.approx(5.0)
    # the fork's env steps taken one iteration's worth before the first row
    assert second["candidate_env_steps_since_fork"] == 42


def test_a_fork_outside_the_log_or_a_too_short_overlap_is_refused(reference, candidate):
    with pytest.raises(CompareError, match="fork iteration 98 is outside"):
        curve_since_fork(reference, 98)
    with pytest.raises(CompareError, match="fork iteration 111 is outside"):
        curve_since_fork(reference, 111)
    ref = curve_since_fork(reference, 103)
    cand = curve_since_fork(candidate, 50)
    with pytest.raises(CompareError, match="fewer than --every 10"):
        compare(ref, cand, every=10)


def test_a_log_without_stairs_columns_is_refused(tmp_path):
    path = tmp_path / "flat.csv"
    path.write_text("iteration,env_steps,fall_fraction,success_0_slope\n1,10,0.1,0.5\n")
    with pytest.raises(CompareError, match="success_\\*_stairs"):
        curve_since_fork(path, 1)


def test_cli_writes_table_csv_and_png(reference, candidate, tmp_path, capsys):
    class Args:
        pass
    args = Args()
    args.reference, args.reference_fork, args.reference_label = reference, 103, "main"
    args.candidate, args.candidate_fork, args.candidate_label = candidate, 50, "no_bool"
    args.every, args.stairs_top_level, args.out = 3, 11, tmp_path / "out"
    assert run(args) == 0
    printed = capsys.readouterr().out
    assert "| 3 | 40.0 / 20.0 | 1.75 / 2.00 | 75.0 / 100.0 | 0.30 / 0.20 |" in printed
    assert (tmp_path / "out" / "compare.md").read_text().strip() in printed
    with open(tmp_path / "out" / "compare.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["iterations_since_fork"] for r in rows] == ["3", "6"]
    assert (tmp_path / "out" / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    args.reference_fork = 500
    assert run(args) == 2
    assert "outside the logged iterations" in capsys.readouterr().err
