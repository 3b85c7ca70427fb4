"""Two runs' learning curves side by side, aligned at iterations since each one's fork.

An ablation forked from a checkpoint of the main line is compared with the main line at equal
training after the fork: ``--reference-fork`` and ``--candidate-fork`` are the iterations
where each curve's compared part starts (the main line's may differ from the ablation's when
the main line changed its config later than the checkpoint the ablation forked from). Each row
is the mean over the ``--every`` iterations that end at its offset, per run: the stairs
columns' training success and curriculum level (mean of the columns named ``*_stairs``), the
other columns' success, and the fall fraction. Reads ``progress.csv`` (every iteration) or a
shipped ``training_curve.csv`` (every N-th); both have the same column names.

    ./run compare --reference models/checkpoints/ascento_scratch_wip/training_curve.csv \\
        --reference-fork 3319 --candidate runs/b1/progress.csv --candidate-fork 3030 \\
        --every 200 --out runs/b1/compare
"""
from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ascento_train.curve import read_progress, write_png_lines

QUANTITIES = ("stairs_success", "stairs_level", "other_success", "fall_fraction")


class CompareError(ValueError):
    pass


@dataclass
class Curve:
    """One run's compared quantities per logged iteration (NaN where nothing was logged)."""
    iterations_since_fork: np.ndarray
    env_steps_since_fork: np.ndarray
    values: dict[str, np.ndarray]


def _column_mean(data: np.ndarray, indices: list[int]) -> np.ndarray:
    block = data[:, indices]
    counts = np.sum(~np.isnan(block), axis=1)
    sums = np.nansum(block, axis=1)
    return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def curve_since_fork(path: Path, fork_iteration: int) -> Curve:
    header, data = read_progress(Path(path))
    for name in ("iteration", "env_steps", "fall_fraction"):
        if name not in header:
            raise CompareError(f"{path}: no column '{name}'")
    stairs_success = [i for i, h in enumerate(header)
                      if h.startswith("success_") and h.endswith("_stairs")]
    stairs_level = [i for i, h in enumerate(header)
                    if h.startswith("level_") and h.endswith("_stairs")]
    other_success = [i for i, h in enumerate(header)
                     if h.startswith("success_") and not h.endswith("_stairs")]
    if not stairs_success or not stairs_level or not other_success:
        raise CompareError(f"{path}: needs success_*_stairs, level_*_stairs and other "
                           f"success_* columns; has {header}")
    if data.size == 0:
        raise CompareError(f"{path}: no rows")
    iterations = data[:, header.index("iteration")]
    steps = data[:, header.index("env_steps")]
    # A resumed run's progress.csv starts one iteration after the checkpoint it forked from.
    starts_after_fork = fork_iteration == iterations[0] - 1 and len(iterations) > 1
    if not starts_after_fork and not iterations[0] <= fork_iteration <= iterations[-1]:
        raise CompareError(f"{path}: fork iteration {fork_iteration} is outside the logged "
                           f"iterations {int(iterations[0])}-{int(iterations[-1])} (and is not "
                           f"the iteration just before them)")
    if starts_after_fork:
        fork_steps = steps[0] - (steps[1] - steps[0]) / (iterations[1] - iterations[0])
    else:
        fork_steps = steps[np.flatnonzero(iterations <= fork_iteration)[-1]]
    after = iterations > fork_iteration
    data = data[after]
    return Curve(iterations_since_fork=iterations[after] - fork_iteration,
                 env_steps_since_fork=steps[after] - fork_steps,
                 values={"stairs_success": _column_mean(data, stairs_success),
                         "stairs_level": _column_mean(data, stairs_level),
                         "other_success": _column_mean(data, other_success),
                         "fall_fraction": data[:, header.index("fall_fraction")]})


def binned(curve: Curve, every: int, until: int) -> list[dict]:
    """Rows at offsets every, 2 every, ... up to ``until``: each quantity's mean over the
    iterations (offset - every, offset]; NaN where the run logged none there."""
    if every <= 0:
        raise CompareError(f"--every must be positive, got {every}")
    rows = []
    for offset in range(every, until + 1, every):
        inside = (curve.iterations_since_fork > offset - every) & \
                 (curve.iterations_since_fork <= offset)
        row = {"iterations_since_fork": offset,
               "env_steps_since_fork": (float(curve.env_steps_since_fork[inside].max())
                                        if inside.any() else float("nan"))}
        for name in QUANTITIES:
            v = curve.values[name][inside]
            v = v[~np.isnan(v)]
            row[name] = float(v.mean()) if v.size else float("nan")
        rows.append(row)
    return rows


def compare(reference: Curve, candidate: Curve, every: int) -> list[dict]:
    """One row per offset up to the shorter run's end (the candidate's, usually)."""
    until = int(min(reference.iterations_since_fork.max(initial=0),
                    candidate.iterations_since_fork.max(initial=0)))
    if until < every:
        raise CompareError(f"the runs overlap for {until} iterations after their forks, "
                           f"fewer than --every {every}")
    rows = []
    for ref, cand in zip(binned(reference, every, until), binned(candidate, every, until)):
        row = {"iterations_since_fork": ref["iterations_since_fork"],
               "reference_env_steps_since_fork": ref["env_steps_since_fork"],
               "candidate_env_steps_since_fork": cand["env_steps_since_fork"]}
        for name in QUANTITIES:
            row[f"reference_{name}"] = ref[name]
            row[f"candidate_{name}"] = cand[name]
        rows.append(row)
    return rows


def _pct(v: float) -> str:
    return "-" if np.isnan(v) else f"{100 * v:.1f}"


def _num(v: float) -> str:
    return "-" if np.isnan(v) else f"{v:.2f}"


def markdown_table(rows: list[dict], reference_label: str, candidate_label: str) -> str:
    r, c = reference_label, candidate_label
    lines = [f"| iterations since fork | stairs success % ({r} / {c}) | stairs level "
             f"({r} / {c}) | other columns success % ({r} / {c}) | fall fraction ({r} / {c}) |",
             "|---|---|---|---|---|"]
    for row in rows:
        lines.append(
            f"| {row['iterations_since_fork']} "
            f"| {_pct(row['reference_stairs_success'])} / {_pct(row['candidate_stairs_success'])} "
            f"| {_num(row['reference_stairs_level'])} / {_num(row['candidate_stairs_level'])} "
            f"| {_pct(row['reference_other_success'])} / {_pct(row['candidate_other_success'])} "
            f"| {_num(row['reference_fall_fraction'])} / {_num(row['candidate_fall_fraction'])} |")
    return "\n".join(lines)


def write_outputs(rows: list[dict], out_dir: Path, reference_label: str,
                  candidate_label: str, top_level: int) -> None:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / "compare.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: ("%.6g" % v) for k, v in row.items()})
    (out_dir / "compare.md").write_text(markdown_table(rows, reference_label, candidate_label)
                                        + "\n")
    x = np.array([row["iterations_since_fork"] for row in rows], dtype=np.float64)
    # Colours follow curve.COLORS: the reference in blues (success dark, level light), the
    # candidate in orange (success) and green (level); levels as a fraction of the top level.
    series = [np.array([row["reference_stairs_success"] for row in rows]),
              np.array([row["reference_stairs_level"] for row in rows]) / top_level,
              np.array([row["candidate_stairs_success"] for row in rows]),
              np.array([row["candidate_stairs_level"] for row in rows]) / top_level]
    write_png_lines(out_dir / "compare.png", x, series)


def run(args) -> int:
    try:
        reference = curve_since_fork(args.reference, args.reference_fork)
        candidate = curve_since_fork(args.candidate, args.candidate_fork)
        rows = compare(reference, candidate, args.every)
    except (CompareError, FileNotFoundError) as error:
        print(f"ascento compare: {error}", file=sys.stderr)
        return 2
    print(markdown_table(rows, args.reference_label, args.candidate_label))
    if args.out is not None:
        write_outputs(rows, args.out, args.reference_label, args.candidate_label,
                      args.stairs_top_level)
        print(f"wrote {args.out}/compare.csv, compare.md, compare.png (stairs success and "
              f"stairs level / {args.stairs_top_level}: {args.reference_label} dark and light "
              f"blue, {args.candidate_label} orange and green)")
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("compare", help="two runs' learning curves aligned at "
                                   "iterations since their forks (ablation vs main line)",
                                   description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--reference", type=Path, required=True,
                        help="progress.csv or training_curve.csv of the main line")
    parser.add_argument("--reference-fork", type=int, required=True,
                        help="iteration where the reference's compared part starts")
    parser.add_argument("--reference-label", default="main")
    parser.add_argument("--candidate", type=Path, required=True,
                        help="progress.csv or training_curve.csv of the ablation")
    parser.add_argument("--candidate-fork", type=int, required=True,
                        help="iteration where the candidate's compared part starts")
    parser.add_argument("--candidate-label", default="ablation")
    parser.add_argument("--every", type=int, default=200,
                        help="iterations per row (each row is the mean over them)")
    parser.add_argument("--stairs-top-level", type=int, default=11,
                        help="the stairs columns' top level index, to draw levels as a "
                             "fraction of it (11: 10 single-step rows + 2 flights with "
                             "stairs_focus.yaml)")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for compare.csv, compare.md and compare.png")
    parser.set_defaults(func=run)
