"""``ascento select --run-dir DIR``: pick the actor to ship among a training run's snapshots.

PPO's success on the stairs swings by 10-20 points between iterations a few hundred apart (v5:
iteration 12446 67.4 % at 14 cm, iteration 12656 58.0 %, 500 trials each), so the run's last
checkpoint is not the actor to ship. With ``run.snapshot_every_iterations`` the run keeps
``snapshots/checkpoint_<iter>.pt``; this command exports each one (to a temporary folder, as
``ascento export`` does), runs the paper's protocol on the chosen cells (default: single steps of
14 / 18 / 22 cm with stair mode on, "other terrains" with stair mode on and off, 500 trials
each; stair mode off only for a run of the ablation "no bool", which never saw it on) and
prints one row per snapshot. The best is the highest mean success over the step cells among the
snapshots whose other-terrains success, in each stair mode read, is at least ``--min-other``
(target 1 of the training issue: 95 %; stair mode off is how a person drives on flat ground,
and v19's fine-tune lost 3 points there that a stair-mode-on read never saw) and whose cells
have at most ``--max-spinning`` (10 %) spinning trials (mean |yaw rate| above 2 rad/s: every
actor up to v9 spins in place); a tie goes to the later iteration. ``--export-best DIR``
exports that one.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

SNAPSHOT_PATTERN = re.compile(r"checkpoint_(\d+)\.pt$")
DEFAULT_HEIGHTS_M = (0.14, 0.18, 0.22)


def find_snapshots(run_dir: Path, since: int = 0, every: int = 1) -> list[tuple[int, Path]]:
    """(iteration, path) of the run's snapshots from ``since`` on, every ``every``-th one, plus
    the run's checkpoint.pt when it is newer than the last snapshot; oldest first."""
    from ascento_train.train import CHECKPOINT_NAME, SNAPSHOT_DIR, load_checkpoint

    run_dir = Path(run_dir)
    found = []
    for path in sorted((run_dir / SNAPSHOT_DIR).glob("checkpoint_*.pt")):
        match = SNAPSHOT_PATTERN.search(path.name)
        if match and int(match.group(1)) >= since:
            found.append((int(match.group(1)), path))
    found = found[::max(1, every)]
    latest = run_dir / CHECKPOINT_NAME
    if latest.exists():
        iteration = int(load_checkpoint(latest)["iter"])
        if iteration >= since and all(iteration != i for i, _ in found) and \
                (not found or iteration > found[-1][0]):
            found.append((iteration, latest))
    return found


def summarize(iteration: int, path: Path, result: dict) -> dict:
    steps = [c for c in result["cells"] if c["terrain"] == "single_step"]
    other = [c for c in result["cells"] if c["terrain"] == "other_terrains"]
    other_on = [c for c in other if c["stair_mode"]]
    other_off = [c for c in other if not c["stair_mode"]]
    return {"iteration": iteration, "checkpoint": str(path),
            "steps": {f"{round(c['height_m'] * 100)}cm": c["success_rate"] for c in steps},
            "step_falls": {f"{round(c['height_m'] * 100)}cm": c["fall_rate"] for c in steps},
            "step_mean": float(np.mean([c["success_rate"] for c in steps])) if steps else None,
            # Stair mode on's cell, or the only one (an actor of the ablation "no bool").
            "other_terrains": (other_on or other)[0]["success_rate"] if other else None,
            "other_terrains_off": (other_off[0]["success_rate"] if other_on and other_off
                                   else None),
            # The largest share of spinning trials over the cells (docs/training.md: actors up
            # to v9 spin in place); None for results recorded before the metric.
            "spinning": max((c["spinning_rate"] for c in result["cells"] if "spinning_rate" in c),
                            default=None),
            "stair_mode": sorted({bool(c["stair_mode"]) for c in result["cells"]}),
            # Share of the step trials that backed off > 30 cm for a run-up, mean over the
            # heights: high in the troughs of a run's steps (docs/training.md, "runs/a45").
            "backed_off": (float(np.mean([c["backed_off_rate"] for c in steps]))
                           if steps and all("backed_off_rate" in c for c in steps) else None),
            # Share of the step trials that stood below the top without ever lifting a third
            # of the step, mean over the heights: the dips that are not the run-up mode
            # (docs/training.md, "runs/a60", the mode of the smaller swing).
            "not_tried": (float(np.mean([c["not_tried_rate"] for c in steps]))
                          if steps and all("not_tried_rate" in c for c in steps) else None),
            "thigh_contact_ends_trial": result.get("thigh_contact_ends_trial"),
            "disturbed": ((result.get("disturbances") or {}).get("applied") or []),
            "wall_s": round(sum(c["wall_s"] for c in result["cells"]), 1)}


def pick_best(rows: list[dict], min_other: float, max_spinning: float = 1.0) -> dict | None:
    """The row with the highest ``step_mean`` among those whose other-terrains success (each
    stair mode measured) is at least ``min_other`` and whose share of spinning trials (when
    measured) is at most ``max_spinning``; a tie goes to the later iteration."""
    eligible = [r for r in rows if r["step_mean"] is not None
                and all(r.get(key) is None or r[key] >= min_other
                        for key in ("other_terrains", "other_terrains_off"))
                and (r.get("spinning") is None or r["spinning"] <= max_spinning)]
    if not eligible:
        return None
    return max(eligible, key=lambda r: (r["step_mean"], r["iteration"]))


def evaluate_snapshot(path: Path, trials: int, seed: int, heights, include_other: bool,
                      low_base_support_reach_m: float | None = None,
                      hold_first_s: float = 0.0, hold_keeps_stair_mode: bool = False,
                      spawn_yaw_rad: float | None = None,
                      thigh_contact_ends_trial: bool | None = None,
                      other_stair_mode_off: bool = True, disturbed=()) -> dict:
    from ascento_train.evaluate import run_protocol
    from ascento_train.export import export_checkpoint

    with tempfile.TemporaryDirectory(prefix="ascento_select_") as tmp:
        export_checkpoint(path, Path(tmp))
        return run_protocol(Path(tmp), trials, seed, heights, include_other=include_other,
                            stair_modes=(True,),
                            other_stair_modes=(True, False) if other_stair_mode_off else (True,),
                            low_base_support_reach_m=low_base_support_reach_m,
                            hold_first_s=hold_first_s,
                            hold_keeps_stair_mode=hold_keeps_stair_mode,
                            spawn_yaw_rad=spawn_yaw_rad,
                            thigh_contact_ends_trial=thigh_contact_ends_trial,
                            disturbed=disturbed)


AVERAGES_DIR = "averages"


def averaged_snapshots(run_dir: Path, candidates: list[tuple[int, Path]], window: int
                       ) -> tuple[list[tuple[int, Path]], dict[int, list[int]]]:
    """For each candidate snapshot, the weight average of it and the ``window - 1`` snapshots
    of the run before it, written under ``run_dir/averages``, and the iterations each average
    is made of; candidates without that many predecessors are left out (and said so on
    stderr)."""
    from ascento_train.average import write_average

    everything = find_snapshots(run_dir)
    position = {iteration: k for k, (iteration, _) in enumerate(everything)}
    out, sources = [], {}
    for iteration, _ in candidates:
        k = position[iteration]
        if k + 1 < window:
            print(f"ascento select: iteration {iteration} has {k} snapshots before it, "
                  f"--average {window} needs {window - 1}; skipped", file=sys.stderr)
            continue
        target = Path(run_dir) / AVERAGES_DIR / f"average{window}_{iteration:06d}.pt"
        body = write_average([p for _, p in everything[k + 1 - window:k + 1]], target)
        out.append((iteration, target))
        sources[iteration] = [int(s["iteration"]) for s in body["averaged_from"]]
    return out, sources


def format_row(row: dict) -> str:
    steps = " ".join(f"{k} {100 * v:5.1f}%" for k, v in row["steps"].items())
    other = "" if row["other_terrains"] is None else f" | other {100 * row['other_terrains']:5.1f}%"
    if row.get("other_terrains_off") is not None:
        other += f" (off {100 * row['other_terrains_off']:5.1f}%)"
    spin = "" if row.get("spinning") is None else f" | spinning {100 * row['spinning']:5.1f}%"
    backed = "" if row.get("backed_off") is None else \
        f" | backed off {100 * row['backed_off']:5.1f}%"
    not_tried = "" if row.get("not_tried") is None else \
        f" | not tried {100 * row['not_tried']:5.1f}%"
    sources = row.get("averaged_from")
    label = f"it {row['iteration']:6d}" if not sources else \
        f"it {row['iteration']:6d} (mean of {len(sources)}: {sources[0]}-{sources[-1]})"
    return (f"{label} | {steps} | mean {100 * row['step_mean']:5.1f}%{other}"
            f"{spin}{backed}{not_tried} | {row['wall_s']} s")


def run(args) -> int:
    from ascento_train.evaluate import disturbed_names
    from ascento_train.export import export_checkpoint

    disturbed = disturbed_names(args.disturbed)
    if args.average < 1:
        print(f"ascento select: --average {args.average}: must be at least 1", file=sys.stderr)
        return 2
    snapshots = find_snapshots(args.run_dir, args.since, args.every)
    if not snapshots:
        print(f"ascento select: no snapshots in {args.run_dir}/snapshots (set "
              f"run.snapshot_every_iterations) and no checkpoint.pt", file=sys.stderr)
        return 2
    if args.no_other and args.other_stair_mode_on_only:
        print("ascento select: --other-stair-mode-on-only needs the other-terrains cells; "
              "drop it or --no-other", file=sys.stderr)
        return 2
    heights = tuple(args.heights) if args.heights else DEFAULT_HEIGHTS_M
    sources = {}
    if args.average > 1:
        snapshots, sources = averaged_snapshots(args.run_dir, snapshots, args.average)
        if not snapshots:
            print(f"ascento select: --average {args.average}: no snapshot from --since "
                  f"{args.since} on has {args.average - 1} snapshots before it", file=sys.stderr)
            return 2
    rows = []
    for iteration, path in snapshots:
        result = evaluate_snapshot(path, args.trials, args.seed, heights, not args.no_other,
                                   args.low_base_support_reach_m, args.hold_first_s,
                                   args.hold_keeps_stair_mode, args.spawn_yaw_rad,
                                   False if args.thigh_contact_continues else None,
                                   other_stair_mode_off=not args.other_stair_mode_on_only,
                                   disturbed=disturbed)
        rows.append(summarize(iteration, path, result))
        if result.get("stair_mode_note") and not args.json:
            print(f"[select] iteration {iteration}: {result['stair_mode_note']}",
                  file=sys.stderr, flush=True)
        if iteration in sources:
            rows[-1]["averaged_from"] = sources[iteration]
        if not args.json:
            print(format_row(rows[-1]), flush=True)
    best = pick_best(rows, args.min_other, args.max_spinning)
    # The rule the evaluations ran under (the protocol's unless told), from the results.
    thigh_contact_ends_trial = rows[0]["thigh_contact_ends_trial"]
    if best is not None and args.export_best:
        export_checkpoint(Path(best["checkpoint"]), args.export_best)
    out = {"run_dir": str(args.run_dir), "trials": args.trials, "seed": args.seed,
           "hold_first_s": args.hold_first_s, "hold_keeps_stair_mode": args.hold_keeps_stair_mode,
           "spawn_yaw_rad": args.spawn_yaw_rad,
           "thigh_contact_ends_trial": thigh_contact_ends_trial,
           "disturbed": list(disturbed),
           "heights_m": list(heights), "min_other": args.min_other,
           "other_stair_mode_off": not (args.no_other or args.other_stair_mode_on_only),
           "max_spinning": args.max_spinning, "average": args.average, "rows": rows, "best": best,
           "exported_to": str(args.export_best) if best is not None and args.export_best else None}
    if args.json:
        print(json.dumps(out))
    elif best is None:
        print(f"no snapshot has other terrains >= {100 * args.min_other:.0f} % and at most "
              f"{100 * args.max_spinning:.0f} % spinning trials per cell")
    else:
        print(f"best: iteration {best['iteration']} ({best['checkpoint']})"
              + (f", exported to {args.export_best}" if args.export_best else "")
              + ("" if thigh_contact_ends_trial
                 else " (legged_gym's contact rule: --thigh-contact-continues)")
              + (f" (with training's disturbances: {' '.join(disturbed)})"
                 if args.disturbed is not None else ""))
    return 0 if best is not None else 1


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("select", help="evaluate a run's snapshots, pick the best",
                                   description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    from ascento_train.evaluate import add_protocol_arguments

    parser.add_argument("--run-dir", type=Path, required=True, help="training run folder")
    add_protocol_arguments(parser, trials=500, heights_m=DEFAULT_HEIGHTS_M)
    parser.add_argument("--min-other", type=float, default=0.95,
                        help="least other-terrains success of an eligible snapshot, in each "
                        "stair mode read")
    parser.add_argument("--other-stair-mode-on-only", action="store_true",
                        help="read the other terrains with stair mode on only (default: on "
                        "and off, one more cell per snapshot)")
    parser.add_argument("--max-spinning", type=float, default=0.1,
                        help="most share of spinning trials (mean |yaw rate| > 2 rad/s) in any "
                        "cell of an eligible snapshot")
    parser.add_argument("--since", type=int, default=0, help="first iteration considered")
    parser.add_argument("--every", type=int, default=1, help="every N-th snapshot only")
    parser.add_argument("--average", type=int, default=1,
                        help="evaluate the weight average of each snapshot and the N - 1 "
                        "before it (1: the snapshots themselves)")
    parser.add_argument("--export-best", type=Path, default=None,
                        help="export the best snapshot into this folder")
    parser.set_defaults(func=run)
