"""``ascento eval --policy DIR``: the paper's protocol, headless and vectorized.

Cells: single steps of 14/18/22/26/30 cm and "other terrains" (the non-stairs curriculum columns,
all levels), each with stair mode on and off; ``--trials`` episodes per cell (2000 default), one
robot per trial, success = base within 20 cm of the goal at the end of the 6 s episode. The
actor runs from its exported TorchScript file and metadata, as deployed: no observation noise,
no pushes, no delay (``--disturbed``: training's, a variant); friction, mass and motor
strength are drawn from the training ranges.
A trial fails on a fall: base or thigh contact, tilt, a low base or leaving the tile, with the
protocol's definitions (``config/train.yaml``'s ``task`` section as it is now, not the actor's
training record: every actor is measured by the same rule); each cell counts its falls by
cause (``fall_causes``).
Prints one JSON object (``cells``), writes eval.json, eval.md (paper's table) and eval.png.
"""
from __future__ import annotations

import argparse
import json
import struct
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import torch

from ascento_core.contract import ContractError
from ascento_core.math3d import wrap_angle, yaw_from_quat
from ascento_core.terrain import make_terrain
from ascento_train.config import DISTURBANCES, ordered_disturbances

STEP_HEIGHTS_M = (0.14, 0.18, 0.22, 0.26, 0.30)
PAPER_ASCENTO = {  # Table "Simulation Results for Step Climbing", Ascento rows, %
    "bool on": [87.6, 82.3, 69.4, 31.4, 1.4, 97.7],
    "bool off": [23.2, 18.6, 9.6, 0.1, 0.0, 98.1],
}
PAPER_ASCENTO_NO_BOOL = [87.9, 82.5, 47.9, 4.4, 0.0, 62.5]  # the same table, "no bool" ablation
# The same table's ablation rows, keyed by the training config's `ablation` switches, so that
# an ablated actor's table carries the row it is to be compared with.
PAPER_ASCENTO_ABLATIONS = {
    "no_bool": ("no bool (ablation)", PAPER_ASCENTO_NO_BOOL),
    "no_privileged": ("no privileged info (ablation)", [0.0, 0.0, 0.0, 0.0, 0.0, 80.2]),
}
# A step trial's base is "on top" once it has risen by this share of the step.
ON_TOP_FRACTION = 0.7
TRAINED_MAX_STEP_M = 0.22  # heights above this are marked * (higher than trained on, as in the paper)


class EvalTiles:
    """A TileGrid-compatible set of tiles for one evaluation cell."""

    def __init__(self, terrains, stairs_flags, height_resolution_m: float):
        from ascento_train.physics import build_training_spec
        from ascento_train.tiles import HeightMaps, Tile

        self.columns = ["eval"]
        self.num_columns = 1
        self.num_levels = len(terrains)
        self.tiles = [Tile(0, i, t.kind, t, bool(s)) for i, (t, s) in
                      enumerate(zip(terrains, stairs_flags))]
        self.models = [build_training_spec(t).compile() for t in terrains]
        self.heights = HeightMaps(list(terrains), height_resolution_m)
        self.stairs = np.array([bool(s) for s in stairs_flags])
        self.half_extent_m = self.heights.half_extent_m

    def index(self, column, level):
        return np.asarray(level)


def cell_terrains(config, terrain: str, height_m: float | None, seed: int):
    from ascento_train.tiles import tile_terrain

    if terrain == "step":
        return [make_terrain("step", seed, height_m=height_m)], [True]
    kinds = [k for k in config.terrain.columns if k not in config.terrain.stairs_kinds]
    terrains = [tile_terrain(k, level, config.terrain.num_levels, seed + 17 * level)
                for k in sorted(set(kinds)) for level in range(config.terrain.num_levels)]
    return terrains, [False] * len(terrains)


def _pct(rate) -> str:
    """A rate as a table's percentage, '-' where there is none."""
    return "-" if rate is None else f"{100 * rate:.1f}"


def _number(value, digits=2) -> str:
    """A value for a table, '-' where there is none."""
    return "-" if value is None else f"{value:.{digits}f}"


# A trial whose mean |yaw rate| is above this turned more than two full turns in its 6 s: not a
# goal-directed turn. Every actor up to v9 spun in place at ~14 rad/s (docs/training.md).
SPINNING_YAW_RATE_RAD_S = 2.0


def evaluate_cell(policy, contract, config, terrain: str, height_m: float | None,
                  stair_mode: bool, trials: int, seed: int, hold_first_s: float = 0.0,
                  hold_keeps_stair_mode: bool = False, disturbed=()) -> dict:
    from ascento_train.env import TERMINATION_CAUSES, AscentoStairEnv

    terrains, stairs = cell_terrains(config, terrain, height_m, seed)
    tiles = EvalTiles(terrains, stairs, config.terrain.height_grid_resolution_m)
    # Spread trials evenly over the cell's tiles (levels of the one column).
    env = AscentoStairEnv(config, trials, seed=seed, tiles=tiles, training=False,
                          compute_critic=False, initial_levels=np.arange(trials) % len(terrains),
                          disturbances=tuple(disturbed))
    env.stair_mode_override = 1.0 if stair_mode else 0.0
    env.hold_first_s = hold_first_s if hold_first_s > 0.0 else None
    env.hold_keeps_stair_mode = hold_keeps_stair_mode
    env.reset()
    obs = env.get_observations()["policy"]
    # Drawn at the reset over the robot's height command range, as in training; a trial keeps it.
    height_command = env.height_command.copy()
    result = np.full(trials, np.nan)
    fell = np.zeros(trials, dtype=bool)
    cause = np.full(trials, -1)
    yaw_rate = np.full(trials, np.nan)
    bearing_error = np.full(trials, np.nan)
    clip = contract.action_clip
    # Where step trials fail (docs/training.md): the base's farthest advance past the riser, its
    # highest rise, and its height on the last state of the trial (the state before the step
    # that ends it; after that step the env is reset to a new spawn).
    riser_x = terrains[0].info.get("step_x_m") if terrain == "step" else None
    start_z = env.physics.qpos[:, 2].copy()
    max_advance = np.full(trials, -np.inf)
    max_rise = np.zeros(trials)
    last_rise = np.zeros(trials)
    # Backing off before the riser for a run-up (found on v7: the trials that never reach the
    # riser drive to ~0.35 m of it, back up 0.2-1 m and run out of the 6 s).
    max_retreat = np.zeros(trials)
    spawn_distance = (riser_x - env.spawn_xy[:, 0]) if riser_x is not None else None
    # Per trial, for `--per-trial` and the goal-direction table: where the goal lay from the
    # spawn (the goal after a hold, when there is one), and the distance left at each whole
    # second after the go (how fast a trial closes in, not only where it ends).
    start_goal_xy = np.where((env.go_step > 0)[:, None], env.pending_goal_xy, env.goal_xy)
    start_to_goal = start_goal_xy - env.spawn_xy
    start_goal_distance = np.linalg.norm(start_to_goal, axis=1)
    spawn_yaw = yaw_from_quat(env.physics.qpos[:, 3:7])
    start_goal_bearing = wrap_angle(np.arctan2(start_to_goal[:, 1], start_to_goal[:, 0]) - spawn_yaw)
    progress_s = np.arange(1, int(round(config.task.episode_length_s)))
    distance_at_s = np.full((trials, progress_s.size), np.nan)
    path_length = np.zeros(trials)
    # The last second's path (a robot that wanders near its goal vs one parked off it) and the
    # goal heading's error on the last state (a goal heading fought against the goal position).
    recent_steps = max(1, int(round(1.0 / env.dt)))
    recent_path = np.zeros((recent_steps, trials))
    heading_error = np.full(trials, np.nan)
    last_xy = env.physics.qpos[:, :2].copy()
    # With a hold first: how far the trial had turned from its held heading (the spawn's) and
    # driven from its spawn when the go came, the state the climb starts from.
    heading_error_at_go = np.full(trials, np.nan)
    drift_at_go = np.full(trials, np.nan)
    # A thigh touched anything before the trial ended: a fall under the protocol's rule, a
    # contact the trial survives under legged_gym's (task.terminate_on_thigh_contact false).
    thigh_touched = np.zeros(trials, dtype=bool)
    physics_s0, physics_steps0 = env.physics.step_wall_s, env.physics.stepped_env_substeps
    t0 = time.monotonic()
    with torch.inference_mode():
        for _ in range(int(env.episode_steps.max())):
            running = np.isnan(result)
            if riser_x is not None:
                qpos = env.physics.qpos
                last_rise = np.where(running, qpos[:, 2] - start_z, last_rise)
                max_rise = np.where(running, np.maximum(max_rise, last_rise), max_rise)
                advance = qpos[:, 0] - riser_x
                max_advance = np.where(running, np.maximum(max_advance, advance), max_advance)
                below_top = running & (last_rise < ON_TOP_FRACTION * height_m)
                max_retreat = np.where(below_top, np.maximum(max_retreat, max_advance - advance),
                                       max_retreat)
            xy = env.physics.qpos[:, :2]
            moved = np.where(running, np.linalg.norm(xy - last_xy, axis=1), 0.0)
            path_length += moved
            slot = (env.step_count % recent_steps, np.arange(trials))
            recent_path[slot] = np.where(running, moved, recent_path[slot])
            yaw = yaw_from_quat(env.physics.qpos[:, 3:7])
            heading_error = np.where(running, wrap_angle(env.goal_yaw - yaw), heading_error)
            last_xy = xy.copy()
            # The go has just replaced the held goal (the spawn and its heading): measure
            # against the spawn heading, on the state the first step after the go starts from.
            at_go = running & (env.go_step > 0) & (env.step_count == env.go_step)
            heading_error_at_go[at_go] = np.abs(wrap_angle(yaw[at_go] - spawn_yaw[at_go]))
            drift_at_go[at_go] = np.linalg.norm(xy[at_go] - env.spawn_xy[at_go], axis=1)
            since_go_s = (env.step_count - env.go_step) * env.dt
            for j, t in enumerate(progress_s):
                now = running & (np.abs(since_go_s - t) < 0.5 * env.dt)
                distance_at_s[now, j] = np.linalg.norm(env.goal_xy[now] - xy[now], axis=1)
            actions = torch.clamp(policy(obs), -clip, clip)
            obs_td, _, _, extras = env.step(actions)
            obs = obs_td["policy"]
            # The env's record, not the physics': a trial that a thigh contact ended has been
            # reset in this step, and the physics reads the restarted robot's contacts.
            thigh_touched |= running & (env.last_body_contacts[:, 1:3] > 0).any(axis=1)
            episodes = extras.get("episodes")
            if episodes is not None:
                ids = episodes["env_ids"]
                first = np.isnan(result[ids])
                result[ids[first]] = episodes["final_distance"][first]
                fell[ids[first]] = episodes["fell"][first]
                cause[ids[first]] = episodes["cause"][first]
                yaw_rate[ids[first]] = episodes["yaw_rate_abs_mean_rad_s"][first]
                bearing_error[ids[first]] = episodes["final_bearing_error_rad"][first]
                env.active_envs = np.isnan(result)
            if not np.isnan(result).any():
                break
    success = result < config.task.success_radius_m
    cell = {"terrain": "single_step" if terrain == "step" else "other_terrains",
            "height_m": height_m, "stair_mode": bool(stair_mode), "trials": int(trials),
            "success_rate": float(success.mean()), "fall_rate": float(fell.mean()),
            "median_final_distance_m": float(np.median(np.where(np.isfinite(result), result, 99.0))),
            "wall_s": round(time.monotonic() - t0, 2),
            # The part of wall_s spent inside the physics calls, and the env physics steps they
            # took: the floor the task logic around them cannot go under (`./run bench eval`).
            "physics_s": round(env.physics.step_wall_s - physics_s0, 2),
            "physics_env_steps": int(env.physics.stepped_env_substeps - physics_steps0),
            "hold_first_s": float(hold_first_s),
            "hold_keeps_stair_mode": bool(hold_keeps_stair_mode),
            "fall_causes": {name: float((cause == i).mean())
                            for i, name in enumerate(TERMINATION_CAUSES) if (cause == i).any()},
            "yaw_rate_abs_p50_rad_s": float(np.nanmedian(yaw_rate)),
            "spinning_rate": float((yaw_rate > SPINNING_YAW_RATE_RAD_S).mean()),
            "thigh_touched_rate": float(thigh_touched.mean()),
            "thigh_contact_ends_trial": bool(config.task.terminate_on_thigh_contact),
            "disturbed": list(ordered_disturbances(disturbed))}
    if "pushes" in disturbed:
        cell["pushes_per_trial"] = float(env.counters["pushes"]) / trials
    if hold_first_s > 0.0:
        cell.update(hold_outcomes(success, heading_error_at_go, drift_at_go))
    # The levels were set above and an evaluation env never moves them.
    trial_kinds = [terrains[level].kind for level in env.curriculum.levels]
    if riser_x is not None:
        cell.update(step_outcomes(success, fell, max_advance, max_rise, last_rise, height_m))
        cell.update(approach_outcomes(success, max_retreat, spawn_distance,
                                      config.task.spawn_distance_to_step_m))
        cell.update(height_command_outcomes(success, thigh_touched, height_command,
                                            env.robot.height_command_range_m))
    else:
        cell.update(rates_by_kind(trial_kinds, success, fell))
        cell.update(near_miss_outcomes(result, fell, bearing_error, config.task.success_radius_m,
                                       last_second_path_m=recent_path.sum(axis=0),
                                       final_heading_error_rad=heading_error))
        cell.update(goal_direction_outcomes(start_goal_bearing, start_goal_distance, success,
                                            fell, distance_at_s))
    cell["per_trial"] = {
        "kind": trial_kinds, "level": env.curriculum.levels.astype(int).tolist(),
        "start_goal_distance_m": start_goal_distance, "start_goal_bearing_rad": start_goal_bearing,
        "final_distance_m": result, "success": success, "fell": fell, "cause": cause,
        "thigh_touched": thigh_touched, "height_command_m": height_command,
        "final_bearing_error_rad": bearing_error, "yaw_rate_abs_mean_rad_s": yaw_rate,
        "path_length_m": path_length, "last_second_path_m": recent_path.sum(axis=0),
        "final_heading_error_rad": heading_error,
        "heading_error_at_go_rad": heading_error_at_go, "drift_at_go_m": drift_at_go,
        **{f"distance_at_{t}s_m": distance_at_s[:, j] for j, t in enumerate(progress_s)}}
    return cell


# Bins of |heading - held heading| at the go of a hold-first trial (rad). Found with them on
# ascento_stairs_v12 (600 trials of 14 cm after a 2 s hold): 68 / 60 / 41 / 10 % success.
HOLD_HEADING_BINS_RAD = ((0.0, 0.1), (0.1, 0.25), (0.25, 0.5), (0.5, np.inf))


def hold_outcomes(success, heading_error_at_go_rad, drift_at_go_m) -> dict:
    """How a cell's trials stood when the go came after ``--hold-first-s``: the p50 / p90 of
    |heading - held heading| (rad) and of the distance from the spawn (m), over the trials still
    running at the go (a trial that fell while holding has NaN and counts in no bin), and the
    success rate by ``HOLD_HEADING_BINS_RAD``. Why: after a 2 s hold ascento_stairs_v12 faced
    a median 0.34 rad off its step, and that heading decided the climb."""
    error = np.asarray(heading_error_at_go_rad, dtype=np.float64)
    drift = np.asarray(drift_at_go_m, dtype=np.float64)
    success = np.asarray(success, dtype=bool)
    held = np.isfinite(error)

    def quantile(values, q):
        return float(np.quantile(values[held], q)) if held.any() else None

    bins = []
    for lo, hi in HOLD_HEADING_BINS_RAD:
        m = held & (error >= lo) & (error < hi)
        bins.append({"lo_rad": lo, "hi_rad": None if np.isinf(hi) else hi, "trials": int(m.sum()),
                     "success_rate": float(success[m].mean()) if m.any() else None})
    return {"held_to_go_trials": int(held.sum()),
            "heading_error_at_go_p50_rad": quantile(error, 0.5),
            "heading_error_at_go_p90_rad": quantile(error, 0.9),
            "drift_at_go_p50_m": quantile(drift, 0.5), "drift_at_go_p90_m": quantile(drift, 0.9),
            "success_by_heading_at_go": bins}


# Goal-direction bins of an other-terrains cell, by |bearing of the goal from the spawn heading|:
# ahead, beside, behind (rad). A wheeled biped drives along its heading only, so a goal beside
# it needs a turn and one behind it a turn or reversing.
GOAL_DIRECTION_BINS_RAD = (("ahead", 0.0, np.pi / 4), ("beside", np.pi / 4, 3 * np.pi / 4),
                           ("behind", 3 * np.pi / 4, np.pi + 1e-9))


def goal_direction_outcomes(start_goal_bearing_rad, start_goal_distance_m, success, fell,
                            distance_at_s_m) -> dict:
    """Success and fall rates of an other-terrains cell by where the goal lay from the spawn
    (``GOAL_DIRECTION_BINS_RAD``), and the median distance still to go at each whole second of
    the trial over the trials whose goal was at least 0.5 m away (NaN once a trial ended early:
    those medians are over the trials still running). Found for: v10 with stair mode on stops
    short on 14 % of other-terrains trials against 2 % with it off."""
    bearing = np.abs(np.asarray(start_goal_bearing_rad, dtype=np.float64))
    success, fell = np.asarray(success), np.asarray(fell)
    by_direction = {}
    for name, lo, hi in GOAL_DIRECTION_BINS_RAD:
        m = (bearing >= lo) & (bearing < hi)
        by_direction[name] = {"trials": int(m.sum()),
                              "success_rate": float(success[m].mean()) if m.any() else None,
                              "fall_rate": float(fell[m].mean()) if m.any() else None}
    far = np.asarray(start_goal_distance_m) >= 0.5
    remaining = np.asarray(distance_at_s_m, dtype=np.float64)[far]
    medians = [float(np.nanmedian(col)) if np.isfinite(col).any() else None
               for col in remaining.T]
    return {"by_goal_direction": by_direction, "far_goal_trials": int(far.sum()),
            "far_goal_distance_left_p50_m": medians}


def near_miss_outcomes(final_distance_m, fell, final_bearing_error_rad, success_radius_m,
                       near_miss_max_m: float = 0.6, *, last_second_path_m=None,
                       final_heading_error_rad=None) -> dict:
    """How the trials that ended upright but missed, within ``near_miss_max_m`` of the goal,
    stood at the end: ``near_miss_rate`` (share of all trials) and the median |bearing error| of
    those trials, rad (0 = facing the goal, pi/2 = beside it). Found on the fresh start of
    2026-12-18: it stopped 0.3-0.5 m beside its goals at a median 1.8 rad, having never turned.

    With ``last_second_path_m`` (per trial, m driven in the trial's last second), the median of
    the near misses and of the successes: a near miss that still drives ~0.2 m/s with the goal
    beside it circles the goal, one that drives ~0 has parked (v11, 2026-12-21: 0.22 against
    0.04 m). With ``final_heading_error_rad`` (goal heading - base yaw at the end), the median
    |error| of the successes: ~pi/2 means the heading command is not held at the goal."""
    final = np.asarray(final_distance_m, dtype=np.float64)
    fell = np.asarray(fell, dtype=bool)
    near = ~fell & (final >= success_radius_m) & (final < near_miss_max_m)
    success = final < success_radius_m  # the cell's rule: a fall's final distance is inf
    bearing = np.abs(np.asarray(final_bearing_error_rad, dtype=np.float64))[near]
    out = {"near_miss_rate": float(near.mean()),
           "near_miss_bearing_error_p50_rad": float(np.median(bearing)) if bearing.size else None,
           "near_miss_band_m": [float(success_radius_m), float(near_miss_max_m)]}

    def median_over(values, mask, absolute=False):
        v = np.asarray(values, dtype=np.float64)[mask]
        return float(np.median(np.abs(v) if absolute else v)) if v.size else None

    if last_second_path_m is not None:
        out["near_miss_last_second_path_p50_m"] = median_over(last_second_path_m, near)
        out["success_last_second_path_p50_m"] = median_over(last_second_path_m, success)
    if final_heading_error_rad is not None:
        out["success_heading_error_p50_rad"] = median_over(final_heading_error_rad, success,
                                                           absolute=True)
    return out


def rates_by_kind(kinds, success, fell) -> dict:
    """Success and fall rates of an other-terrains cell per terrain kind (target 1 names them:
    flat, slopes, pyramids, obstacles), so that a cell under 95 % says which kind it loses on.
    ``kinds``, ``success`` and ``fell``: one entry per trial."""
    kinds = np.asarray(kinds)
    names = sorted(set(kinds.tolist()))
    return {"success_by_kind": {k: float(np.asarray(success)[kinds == k].mean()) for k in names},
            "fall_by_kind": {k: float(np.asarray(fell)[kinds == k].mean()) for k in names},
            "trials_by_kind": {k: int((kinds == k).sum()) for k in names}}


def approach_outcomes(success, max_retreat_m, spawn_distance_m, spawn_range_m,
                      backed_off_m: float = 0.3) -> dict:
    """How a step cell's trials approach the riser: the share whose base backed off by more than
    ``backed_off_m`` from its farthest advance while still below the top (a run-up taken again),
    the success rate of those, and the success rate of the near and far half of the spawn range
    (``spawn_distance_m``: the spawn's distance before the riser, m). Rates of an empty group
    are None."""
    success = np.asarray(success)
    backed = np.asarray(max_retreat_m) > backed_off_m
    middle = 0.5 * (spawn_range_m[0] + spawn_range_m[1])
    near = np.asarray(spawn_distance_m) < middle

    def rate(mask):
        return float(success[mask].mean()) if mask.any() else None

    return {"backed_off_rate": float(backed.mean()), "backed_off_success_rate": rate(backed),
            "near_spawn_success_rate": rate(near), "far_spawn_success_rate": rate(~near),
            "spawn_split_m": float(middle)}


HEIGHT_COMMAND_BINS = 4


def height_command_outcomes(success, thigh_touched, height_command_m, command_range_m,
                            bins: int = HEIGHT_COMMAND_BINS) -> dict:
    """A step cell's success and thigh-touch rates per equal bin of the trials' height command
    (m, over ``command_range_m``; the last bin includes its upper edge). Why: in the model's
    home pose (base 0.463 m up) the knee sits 0.28 m up and 0.12 m ahead of the hip, level
    with a 26 cm step's edge, and most 26 cm trials end on a thigh touch; whether the body
    height an operator commands decides the climb is a deployment question. Rates of an empty
    bin are None."""
    success = np.asarray(success, dtype=bool)
    touched = np.asarray(thigh_touched, dtype=bool)
    command = np.asarray(height_command_m, dtype=np.float64)
    edges = np.linspace(command_range_m[0], command_range_m[1], bins + 1)
    index = np.clip(np.searchsorted(edges, command, side="right") - 1, 0, bins - 1)
    rows = []
    for b in range(bins):
        mask = index == b
        rows.append({"low_m": float(edges[b]), "high_m": float(edges[b + 1]),
                     "trials": int(mask.sum()),
                     "success_rate": float(success[mask].mean()) if mask.any() else None,
                     "thigh_touched_rate": float(touched[mask].mean()) if mask.any() else None})
    return {"by_height_command": rows}


def step_outcomes(success, fell, max_advance_m, max_rise_m, last_rise_m, height_m) -> dict:
    """Shares of a step cell's trials: the base came within 0.25 m of the riser; it ended on
    top (last base height >= 70 % of the step above its start) without success (on top, off
    the goal); it did not get up, did not fall and its base had risen by more than a third of
    the step at some point (tried: one wheel up and the other not, or up and back down); it did
    not get up, did not fall and its base never rose by more than a third of the step (did not
    try), and the part of those that never came within 0.25 m of the riser; and the median of
    the highest rise of the base, m.

    Why "did not try": the dips of a run's step reads that are not the run-up mode (runs/a60's
    snapshot 19400: 22 cm 63.8 % against 19600's 79.7 %, 600 trials) are trials that reach
    the riser, drive to and fro before it without lifting and run out of the 6 s (21.3 % of
    19400's trials, 7.2 % of 19600's)."""
    on_top = last_rise_m >= ON_TOP_FRACTION * height_m
    reached = max_advance_m >= -0.25
    failed_standing = ~success & ~fell
    not_tried = failed_standing & ~on_top & (max_rise_m <= height_m / 3)
    return {"reached_riser_rate": float(reached.mean()),
            "on_top_off_goal_rate": float((failed_standing & on_top).mean()),
            "tried_not_up_rate": float((failed_standing & ~on_top
                                        & (max_rise_m > height_m / 3)).mean()),
            "not_tried_rate": float(not_tried.mean()),
            "not_tried_short_of_riser_rate": float((not_tried & ~reached).mean()),
            "max_base_rise_m_p50": float(np.median(max_rise_m))}


def evaluation_config(contract, low_base_support_reach_m: float | None = None,
                      thigh_contact_ends_trial: bool | None = None):
    from ascento_core.config import load_config
    from ascento_train.config import TrainConfig, load_train_config

    current = load_train_config()
    protocol = current.task
    recorded = recorded_training_config(contract)
    config = load_config(TrainConfig, recorded) if recorded else current
    # What counts as a fall is the protocol's, whatever the actor was trained with.
    config.task.max_tilt_rad = protocol.max_tilt_rad
    config.task.min_base_height_m = protocol.min_base_height_m
    config.task.low_base_support_reach_m = (protocol.low_base_support_reach_m
                                            if low_base_support_reach_m is None
                                            else float(low_base_support_reach_m))
    config.task.terminate_on_thigh_contact = (protocol.terminate_on_thigh_contact
                                              if thigh_contact_ends_trial is None
                                              else bool(thigh_contact_ends_trial))
    config.task.success_radius_m = protocol.success_radius_m
    # Threads are this host's, not the training run's (config/side_by_side.yaml trains on one
    # core each): they change the wall time of a cell, never its results.
    config.sim.physics_threads = current.sim.physics_threads
    config.run.torch_threads = current.run.torch_threads
    config.run.learn_torch_threads = current.run.learn_torch_threads
    # Deployment conditions: the actor decodes with the contract's scales; the ablation switch
    # "no bool" is replaced by the cell's stair mode.
    config.actions.leg_scale_rad = next(a["scale"] for a in contract.actions if a["kind"] == "position")
    config.actions.wheel_scale_rad_s = next(a["scale"] for a in contract.actions if a["kind"] == "velocity")
    config.actions.clip = contract.action_clip
    config.ablation.no_bool = False
    config.task.hold_position_fraction = 0.0
    config.task.stairs_spawn_yaw_wide_fraction = 0.0  # the paper's spawn (--spawn-yaw-rad: all)
    # A cell is one column of its own tiles: the training's share of envs per column is moot.
    config.terrain.column_env_weights = []
    config.terrain.column_min_levels = []
    return config


def run_protocol(policy_dir: Path, trials: int = 2000, seed: int = 12345,
                 heights=STEP_HEIGHTS_M, include_other: bool = True, stair_modes=(True, False),
                 progress=None, low_base_support_reach_m: float | None = None,
                 hold_first_s: float = 0.0, hold_keeps_stair_mode: bool = False,
                 per_trial: list | None = None, spawn_yaw_rad: float | None = None,
                 thigh_contact_ends_trial: bool | None = None,
                 other_stair_modes=None, disturbed=()) -> dict:
    """The protocol's cells for the exported actor in ``policy_dir``. ``other_stair_modes``:
    the stair modes of the other-terrains cells (None = ``stair_modes``'), e.g. a read of the
    steps with stair mode on and of the other terrains in both modes. ``per_trial``: a list
    that gets one ``(cell summary, {column: per-trial values})`` pair per cell; the summaries
    in the result never carry the per-trial values. ``spawn_yaw_rad``: every step trial
    spawns turned this far from facing the step, either sign (None = the paper's +-0.1 rad; the
    other terrains' spawn headings are random either way). ``thigh_contact_ends_trial``:
    None = the protocol's rule (config/train.yaml's task.terminate_on_thigh_contact), False =
    legged_gym's standard rule (only the base's contact ends a trial). ``disturbed``: which of
    training's disturbances the actor meets (names of ``ascento_train.config.DISTURBANCES``:
    uniform observation noise, the one-step delay, pushes; ``config.randomization``'s values),
    the conditions a real robot adds to the sim's."""
    from ascento_train.export import load_exported

    disturbed = ordered_disturbances(disturbed)

    if not hold_first_s >= 0.0:
        raise ValueError(f"--hold-first-s must be >= 0 s, got {hold_first_s}")
    if hold_keeps_stair_mode and hold_first_s == 0.0:
        raise ValueError("--hold-keeps-stair-mode needs --hold-first-s > 0")
    if spawn_yaw_rad is not None and not 0.0 <= spawn_yaw_rad <= np.pi:
        raise ValueError(f"--spawn-yaw-rad must lie within [0, pi], got {spawn_yaw_rad}")
    torch.set_num_threads(1)
    policy, contract = load_exported(policy_dir)
    config = evaluation_config(contract, low_base_support_reach_m, thigh_contact_ends_trial)
    if spawn_yaw_rad is not None:
        config.task.stairs_spawn_yaw_wide_fraction = 1.0
        config.task.stairs_spawn_yaw_wide_rad = [float(spawn_yaw_rad), float(spawn_yaw_rad)]
    stair_modes = tuple(stair_modes)
    other_stair_modes = stair_modes if other_stair_modes is None else tuple(other_stair_modes)
    stair_mode_note = None
    if trained_without_stair_mode(contract) and True in stair_modes + other_stair_modes:
        # Its network saw stair_mode = 0 only, so a 1 measures nothing it was trained for
        # (trained from scratch, its normalizer's variance of the term is ~0 and a 1 would
        # enter as ~1/eps). Its off cells are its own conditions.
        stair_modes, other_stair_modes = (tuple(m for m in modes if not m) or (False,)
                                          for modes in (stair_modes, other_stair_modes))
        stair_mode_note = ("trained with stair_mode always 0 (ablation no_bool): evaluated "
                           "with stair mode off only")
    cells = []
    # Each mode's steps, then its other terrains: the protocol's order of cells.
    for mode in dict.fromkeys(stair_modes + other_stair_modes):
        kinds = [("step", float(h)) for h in heights] if mode in stair_modes else []
        if include_other and mode in other_stair_modes:
            kinds.append(("other", None))
        for kind, height_m in kinds:
            cells.append(evaluate_cell(policy, contract, config, kind, height_m, mode, trials,
                                       seed, hold_first_s, hold_keeps_stair_mode,
                                       disturbed=disturbed))
            if progress:
                progress(cells[-1])
    for cell in cells:
        table = cell.pop("per_trial")
        if per_trial is not None:
            per_trial.append((cell, table))
    return {"policy": str(policy_dir), "fingerprint": contract.fingerprint, "trials": trials,
            "seed": seed, "success_radius_m": config.task.success_radius_m,
            "low_base_support_reach_m": config.task.low_base_support_reach_m,
            "thigh_contact_ends_trial": bool(config.task.terminate_on_thigh_contact),
            "hold_first_s": float(hold_first_s),
            "hold_keeps_stair_mode": bool(hold_keeps_stair_mode),
            "spawn_yaw_rad": None if spawn_yaw_rad is None else float(spawn_yaw_rad),
            "disturbances": disturbances_record(config, disturbed) if disturbed else None,
            "stair_mode_note": stair_mode_note, "ablations": trained_ablations(contract),
            "cells": cells}


def disturbances_record(config, disturbed) -> dict:
    """What ``--disturbed`` applied (``disturbed``: names of ``DISTURBANCES``), with the
    evaluation configuration's values."""
    rz = config.randomization
    record = {"applied": list(disturbed)}
    if "noise" in disturbed:
        record["observation_noise_level"] = float(rz.observation_noise_level)
    if "delay" in disturbed:
        record["delay_probability"] = float(rz.delay_probability)
    if "pushes" in disturbed:
        record["push_max_speed_m_s"] = float(rz.push_max_speed_m_s)
        record["push_interval_s"] = float(rz.push_interval_s)
    return record


# A turn-in-place trial has turned once its heading is this close to the goal heading.
TURNED_RADIUS_RAD = 0.2


def turn_in_place_outcomes(heading_error_rad: float, final_distance_m, fell,
                           final_heading_error_rad, distance_at_s_m, success_radius_m) -> dict:
    """What an actor does with the goal at its own position and a goal heading
    ``heading_error_rad`` away (either sign): the teleop yaw stick with the position stick at
    rest. ``stayed_rate``: upright and within ``success_radius_m`` of the spawn at the end;
    ``turned_rate``: upright and within ``TURNED_RADIUS_RAD`` of the goal heading at the end;
    ``drift_p50_m`` / ``drift_p90_m``: the median and 90th percentile over the trials of the
    farthest they were from the spawn at a whole second or at the end (falls: while upright),
    which is what a person standing beside the robot sees."""
    final = np.asarray(final_distance_m, dtype=np.float64)
    fell = np.asarray(fell, dtype=bool)
    heading = np.abs(np.asarray(final_heading_error_rad, dtype=np.float64))
    upright = ~fell
    # NaN where a trial had already ended; fmax skips NaN unless a whole row is NaN.
    seconds = np.asarray(distance_at_s_m, dtype=np.float64).reshape(final.size, -1)
    farthest = np.fmax.reduce(np.column_stack([seconds, np.where(upright, final, np.nan)]),
                              axis=1)
    drift = farthest[np.isfinite(farthest)]
    kept = heading[upright]
    return {"heading_error_rad": float(heading_error_rad), "trials": int(final.size),
            "stayed_rate": float((upright & (final < success_radius_m)).mean()),
            "turned_rate": float((upright & (heading < TURNED_RADIUS_RAD)).mean()),
            "fall_rate": float(fell.mean()),
            "final_heading_error_abs_p50_rad": float(np.median(kept)) if kept.size else None,
            "final_heading_error_abs_p90_rad": (float(np.percentile(kept, 90)) if kept.size
                                                else None),
            "drift_p50_m": float(np.median(drift)) if drift.size else None,
            "drift_p90_m": float(np.percentile(drift, 90)) if drift.size else None}


def run_turn_in_place(policy_dir: Path, heading_errors_rad, trials: int = 500,
                      seed: int = 12345, stair_modes=(False, True), progress=None,
                      low_base_support_reach_m: float | None = None) -> dict:
    """Turn-in-place cells on the other-terrains tiles: every trial holds position (goal at
    the spawn) with its goal heading ``e`` away, for each ``e`` in ``heading_errors_rad`` and
    each stair mode, for the episode's 6 s. Not in the paper: what the yaw stick alone does."""
    from ascento_train.export import load_exported

    errors = [float(e) for e in heading_errors_rad]
    bad = [e for e in errors if not 0.0 <= e <= np.pi]
    if bad or not errors:
        raise ValueError(f"--turn-in-place: heading errors must lie within [0, pi] rad, got "
                         f"{errors}")
    torch.set_num_threads(1)
    policy, contract = load_exported(policy_dir)
    config = evaluation_config(contract, low_base_support_reach_m)
    config.task.hold_position_fraction = 1.0
    progress_s = range(1, int(round(config.task.episode_length_s)))
    cells = []
    for mode in stair_modes:
        for e in errors:
            config.task.hold_heading_error_rad = [e, e]
            cell = evaluate_cell(policy, contract, config, "other", None, mode, trials, seed)
            table = cell.pop("per_trial")
            outcome = turn_in_place_outcomes(
                e, table["final_distance_m"], table["fell"], table["final_heading_error_rad"],
                np.stack([table[f"distance_at_{t}s_m"] for t in progress_s], axis=1),
                config.task.success_radius_m)
            outcome.update(stair_mode=bool(mode), wall_s=cell["wall_s"],
                           fall_causes=cell["fall_causes"],
                           yaw_rate_abs_p50_rad_s=cell["yaw_rate_abs_p50_rad_s"])
            cells.append(outcome)
            if progress:
                progress(outcome)
    return {"policy": str(policy_dir), "fingerprint": contract.fingerprint, "trials": trials,
            "seed": seed, "success_radius_m": config.task.success_radius_m,
            "low_base_support_reach_m": config.task.low_base_support_reach_m,
            "turned_radius_rad": TURNED_RADIUS_RAD, "turn_in_place": cells}


def turn_in_place_table(result: dict, name: str = "") -> str:
    lines = [f"Turn in place{f' ({name})' if name else ''}: goal at the spawn, goal heading "
             f"+-e away, {result['trials']} trials per row on the other-terrains tiles, 6 s "
             "(`--turn-in-place`). Stayed: upright within "
             f"{100 * result['success_radius_m']:.0f} cm of the spawn at the end; turned: "
             f"upright within {result['turned_radius_rad']:g} rad of the goal heading at the end.",
             "", "| e (rad) | stair mode | stayed | turned | fell | final heading error p50 / p90 "
             "(rad) | drift p50 / p90 (m) | yaw rate p50 (rad/s) |", "|---|---|---|---|---|---|---|---|"]
    for c in result["turn_in_place"]:
        lines.append(f"| {c['heading_error_rad']:g} | {'on' if c['stair_mode'] else 'off'} | "
                     f"{_pct(c['stayed_rate'])} | {_pct(c['turned_rate'])} | {_pct(c['fall_rate'])} | "
                     f"{_number(c['final_heading_error_abs_p50_rad'])} / "
                     f"{_number(c['final_heading_error_abs_p90_rad'])} | {_number(c['drift_p50_m'])} / "
                     f"{_number(c['drift_p90_m'])} | "
                     f"{_number(c['yaw_rate_abs_p50_rad_s'])} |")
    return "\n".join(lines) + "\n"


def recorded_training_config(contract) -> dict | None:
    """The training config recorded in the actor's metadata, if any."""
    return contract.training.get("config") if isinstance(contract.training, dict) else None


def trained_without_stair_mode(contract) -> bool:
    """Whether the actor was trained with the ablation "no bool" (stair_mode always 0)."""
    return bool(((recorded_training_config(contract) or {}).get("ablation") or {}).get("no_bool"))


def trained_ablations(contract) -> list[str]:
    """The ablation switches that were on in the actor's recorded training config, sorted."""
    switches = (recorded_training_config(contract) or {}).get("ablation") or {}
    return sorted(name for name, on in switches.items() if on is True)


def _cell_name(cell: dict) -> str:
    return "other terrains" if cell["height_m"] is None else f"{round(cell['height_m'] * 100)} cm"


def markdown_table(result: dict, name: str = "") -> str:
    heights = sorted({c["height_m"] for c in result["cells"] if c["height_m"] is not None})
    header = ["Ascento" + (f" ({name})" if name else "")] + [
        ("*" if h > TRAINED_MAX_STEP_M + 1e-9 else "") + f"{round(h * 100)} cm" for h in heights] + \
        ["other terrains"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for mode in (True, False):
        row = [f"bool {'on' if mode else 'off'}"]
        for h in heights:
            cell = next((c for c in result["cells"] if c["stair_mode"] == mode and c["height_m"] == h), None)
            row.append("-" if cell is None else f"{100 * cell['success_rate']:.1f}")
        other = next((c for c in result["cells"] if c["stair_mode"] == mode and c["height_m"] is None), None)
        row.append("-" if other is None else f"{100 * other['success_rate']:.1f}")
        lines.append("| " + " | ".join(row) + " |")
    paper_rows = dict(PAPER_ASCENTO)
    for ablation in result.get("ablations") or ():
        if ablation not in PAPER_ASCENTO_ABLATIONS:
            raise ValueError(f"result['ablations']: {ablation!r} has no row in the paper's table "
                             f"(known: {sorted(PAPER_ASCENTO_ABLATIONS)})")
        label, values = PAPER_ASCENTO_ABLATIONS[ablation]
        paper_rows[label] = values
    for label, values in paper_rows.items():
        # The paper's columns for the heights this table has (a --heights subset), then other.
        paper = {round(h, 3): v for h, v in zip(STEP_HEIGHTS_M, values[:-1])}
        row = [f"{paper[round(h, 3)]:.1f}" if round(h, 3) in paper else "-" for h in heights]
        lines.append(f"| paper, {label} | " + " | ".join(row + [f"{values[-1]:.1f}"]) + " |")
    trials = result["trials"]
    lines.append("")
    lines.append(f"Success rate in %, {trials} trials per cell, success = base within "
                 f"{100 * result['success_radius_m']:.0f} cm of the goal after 6 s. "
                 "* = higher than the paper trained on (the paper's mark; how far this actor's "
                 "own stairs curriculum got is in its training record, docs/training.md). "
                 "Paper rows: the paper's Ascento results (Isaac Gym, 5k iterations x 4096 robots).")
    touched = [c for c in result["cells"] if "thigh_touched_rate" in c]
    if touched:
        rule = ("a thigh touching the terrain ends a trial as a fall (the protocol's rule)"
                if result.get("thigh_contact_ends_trial", True) else
                "a thigh touching the terrain does not end a trial, only the base's contact, "
                "tilt and low base do (legged_gym's standard rule, `--thigh-contact-continues`)")
        lines.append(f"Falls: {rule}. Trials whose thigh touched (%): " + ", ".join(
            f"{_cell_name(c)} {'on' if c['stair_mode'] else 'off'} "
            f"{100 * c['thigh_touched_rate']:.1f}" for c in touched) + ".")
    if result.get("disturbances"):
        d = result["disturbances"]
        parts = []
        if "observation_noise_level" in d:
            parts.append(f"the actor's observation carries training's uniform noise (level "
                         f"{d['observation_noise_level']:g})")
        if "delay_probability" in d:
            parts.append(f"in {100 * d['delay_probability']:.0f} % of the steps it gets the "
                         "previous step's observation (one control period late)")
        if "push_max_speed_m_s" in d:
            parts.append(f"the base is pushed by up to {d['push_max_speed_m_s']:g} m/s every "
                         f"{d['push_interval_s']:g} s")
        lines.append(f"Disturbed (`--disturbed {' '.join(d['applied'])}`, training's "
                     f"disturbances): " + "; ".join(parts) + ".")
    if result.get("stair_mode_note"):
        lines.append(f"This actor was {result['stair_mode_note']}; compare its bool off row with "
                     "the paper's no bool (ablation) row.")
    outcome_cells = [c for c in result["cells"] if "reached_riser_rate" in c]
    if outcome_cells:
        lines += ["", "Where the step trials end (% of trials; `ascento_train.evaluate.step_outcomes`):", "",
                  "| step | stair mode | success | fell | on top, off the goal | tried, not up (one "
                  "wheel up at most) | did not try (of them short of the riser) | reached the "
                  "riser | highest base rise p50 (cm) | backed off > 30 cm (their success) | "
                  "success, near / far spawn |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for c in outcome_cells:
            lines.append(
                f"| {round(c['height_m'] * 100)} cm | {'on' if c['stair_mode'] else 'off'} | "
                f"{100 * c['success_rate']:.1f} | {100 * c['fall_rate']:.1f} | "
                f"{100 * c['on_top_off_goal_rate']:.1f} | {100 * c['tried_not_up_rate']:.1f} | "
                f"{_not_tried(c)} | {100 * c['reached_riser_rate']:.1f} | "
                f"{100 * c['max_base_rise_m_p50']:.1f} | "
                f"{approach_columns(c)} |")
    command_cells = [c for c in outcome_cells if c.get("by_height_command")]
    if command_cells:
        bins = command_cells[0]["by_height_command"]
        lines += ["", "Step trials by their height command (success / thigh touched, % of the "
                  "bin's trials; the command is drawn per trial over the robot's range, as in "
                  "training):", "",
                  "| step | stair mode | " + " | ".join(
                      f"{100 * b['low_m']:.0f}-{100 * b['high_m']:.0f} cm" for b in bins) + " |",
                  "|" + "---|" * (2 + len(bins))]
        for c in command_cells:
            lines.append(
                f"| {round(c['height_m'] * 100)} cm | {'on' if c['stair_mode'] else 'off'} | "
                + " | ".join("-" if b["success_rate"] is None else
                             f"{100 * b['success_rate']:.1f} / {100 * b['thigh_touched_rate']:.1f}"
                             for b in c["by_height_command"]) + " |")
    kind_cells = [c for c in result["cells"] if "success_by_kind" in c]
    if kind_cells:
        kinds = sorted({k for c in kind_cells for k in c["success_by_kind"]})
        lines += ["", "Other terrains by kind (% of the kind's trials, all its curriculum levels; "
                  "success / fell):", "",
                  "| stair mode | " + " | ".join(k.replace("_", " ") for k in kinds) + " |",
                  "|" + "---|" * (1 + len(kinds))]
        for c in kind_cells:
            lines.append(f"| {'on' if c['stair_mode'] else 'off'} | " + " | ".join(
                f"{100 * c['success_by_kind'][k]:.1f} / {100 * c['fall_by_kind'][k]:.1f}"
                if k in c["success_by_kind"] else "-" for k in kinds) + " |")
        near_cells = [c for c in kind_cells if "near_miss_rate" in c]
        if near_cells:
            band_lo_m, band_hi_m = near_cells[0]["near_miss_band_m"]
            lines += ["", "Stopped short on other terrains (upright at the end, "
                      f"{100 * band_lo_m:.0f}-{100 * band_hi_m:.0f} cm from the "
                      "goal; bearing: direction to the goal in the heading frame, 0 = facing it, "
                      "1.57 = beside it):", "",
                      "| stair mode | stopped short (% of trials) | their bearing p50 (rad) | "
                      "their last second's path p50 (m) | the successes' last second's path "
                      "p50 (m) | the successes' final heading error p50 (rad) |",
                      "|---|---|---|---|---|---|"]

            for c in near_cells:
                lines.append(f"| {'on' if c['stair_mode'] else 'off'} | "
                             f"{100 * c['near_miss_rate']:.1f} | "
                             f"{_number(c['near_miss_bearing_error_p50_rad'])} | "
                             f"{_number(c.get('near_miss_last_second_path_p50_m'))} | "
                             f"{_number(c.get('success_last_second_path_p50_m'))} | "
                             f"{_number(c.get('success_heading_error_p50_rad'))} |")
            lines += ["", "(A stopped-short trial that still drives in its last second circles "
                      "the goal; one that does not has parked. A heading error near 1.57 at the "
                      "goal means the heading command is not held there.)"]
    direction_cells = [c for c in kind_cells if "by_goal_direction" in c]
    if direction_cells:
        names = [name for name, _, _ in GOAL_DIRECTION_BINS_RAD]
        lines += ["", "Other terrains by where the goal lay from the spawn heading (success / fell, "
                  "% of the bin's trials; ahead < 45 deg, beside 45-135 deg, behind > 135 deg), and "
                  "the median distance left after each second, over the trials whose goal was at "
                  "least 0.5 m away (cm; over the trials still running):", "",
                  "| stair mode | " + " | ".join(names) + " | distance left at 1, 2, ... s (cm) |",
                  "|" + "---|" * (2 + len(names))]
        for c in direction_cells:
            bins = c["by_goal_direction"]
            left = ", ".join("-" if v is None else f"{100 * v:.0f}"
                             for v in c["far_goal_distance_left_p50_m"])
            lines.append(f"| {'on' if c['stair_mode'] else 'off'} | " + " | ".join(
                "-" if bins[n]["success_rate"] is None else
                f"{100 * bins[n]['success_rate']:.1f} / {100 * bins[n]['fall_rate']:.1f} "
                f"({bins[n]['trials']})" for n in names) + f" | {left} |")
    hold_cells = [c for c in result["cells"] if "success_by_heading_at_go" in c]
    if hold_cells:
        bin_names = [f"{lo:g}-{hi:g}" if np.isfinite(hi) else f"> {lo:g}"
                     for lo, hi in HOLD_HEADING_BINS_RAD]
        lines += ["", "At the go, after the hold (over the trials still up then): |heading - held "
                  "heading| and distance from the spawn, and the success rate by that heading "
                  "error (% of the bin's trials, trials in brackets):", "",
                  "| cell | stair mode | heading error p50 / p90 (rad) | drift p50 / p90 (m) | "
                  + " | ".join(f"{name} rad" for name in bin_names) + " |",
                  "|" + "---|" * (4 + len(bin_names))]
        for c in hold_cells:
            where = _cell_name(c)
            lines.append(
                f"| {where} | {'on' if c['stair_mode'] else 'off'} | "
                f"{_number(c['heading_error_at_go_p50_rad'])} / {_number(c['heading_error_at_go_p90_rad'])} | "
                f"{_number(c['drift_at_go_p50_m'])} / {_number(c['drift_at_go_p90_m'])} | "
                + " | ".join(f"{_pct(b['success_rate'])} ({b['trials']})"
                             for b in c["success_by_heading_at_go"]) + " |")
    cause_cells = [c for c in result["cells"] if "fall_causes" in c]
    if cause_cells:
        from ascento_train.env import TERMINATION_CAUSES

        lines += ["", "Falls by cause (% of trials; the first check that held, in this order; "
                  f"low base: under the support within {result.get('low_base_support_reach_m', 0):g} m):", "",
                  "| cell | stair mode | fell | " + " | ".join(n.replace("_", " ") for n in TERMINATION_CAUSES) + " |",
                  "|" + "---|" * (3 + len(TERMINATION_CAUSES))]
        for c in cause_cells:
            where = _cell_name(c)
            lines.append(f"| {where} | {'on' if c['stair_mode'] else 'off'} | {100 * c['fall_rate']:.1f} | "
                         + " | ".join(f"{100 * c['fall_causes'].get(n, 0.0):.1f}" for n in TERMINATION_CAUSES) + " |")
    spin_cells = [c for c in result["cells"] if "spinning_rate" in c]
    if spin_cells:
        lines += ["", "Turning in place (per trial: mean |base yaw rate| over the trial; spinning = "
                  f"above {SPINNING_YAW_RATE_RAD_S:g} rad/s, more than two turns in 6 s):", "",
                  "| cell | stair mode | mean yaw rate p50 (rad/s) | spinning (% of trials) |",
                  "|---|---|---|---|"]
        for c in spin_cells:
            where = _cell_name(c)
            lines.append(f"| {where} | {'on' if c['stair_mode'] else 'off'} | "
                         f"{c['yaw_rate_abs_p50_rad_s']:.2f} | {100 * c['spinning_rate']:.1f} |")
    return "\n".join(lines) + "\n"


def write_per_trial_csv(path: Path, per_trial: list) -> int:
    """One CSV row per trial of every cell (``run_protocol(per_trial=...)``): the cell's
    terrain, height and stair mode, then the trial's columns. Returns the number of rows."""
    import csv

    rows = 0
    with open(path, "w", newline="") as handle:
        writer = None
        for cell, table in per_trial:
            names = list(table)
            if writer is None:
                header = ["terrain", "height_m", "stair_mode", "trial"] + names
                writer = csv.writer(handle)
                writer.writerow(header)
            elif names != header[4:]:
                raise ValueError(f"per-trial columns differ between cells: {names} vs {header[4:]}")
            for i in range(len(table[names[0]])):
                values = []
                for name in names:
                    v = table[name][i]
                    if isinstance(v, (bool, np.bool_)):
                        values.append(int(v))
                    elif isinstance(v, (float, np.floating)):
                        values.append("" if not np.isfinite(v) else f"{float(v):.4f}")
                    else:
                        values.append(v)
                writer.writerow([cell["terrain"], "" if cell["height_m"] is None else cell["height_m"],
                                 int(cell["stair_mode"]), i] + values)
                rows += 1
    return rows


def _not_tried(cell: dict) -> str:
    # Results recorded before the split (eval.json of v23 and older) have no such key.
    if "not_tried_rate" not in cell:
        return "-"
    return (f"{100 * cell['not_tried_rate']:.1f} "
            f"({100 * cell['not_tried_short_of_riser_rate']:.1f})")


def approach_columns(cell: dict) -> str:
    """The two approach columns of the step table; '-' for cells recorded before they existed."""
    if "backed_off_rate" not in cell:
        return "- | -"
    return (f"{_pct(cell['backed_off_rate'])} ({_pct(cell['backed_off_success_rate'])}) | "
            f"{_pct(cell['near_spawn_success_rate'])} / {_pct(cell['far_spawn_success_rate'])}")


def write_png_bars(path: Path, groups: list[tuple[str, list[float]]], width=640, height=320) -> None:
    """A dependency-free bar chart (no matplotlib in the lock): one group per cell, bars = modes."""
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    margin, n = 30, len(groups)
    colors = [(40, 110, 200), (230, 120, 30), (120, 120, 120), (60, 170, 80)]
    img[height - margin, margin:width - margin] = 0
    img[margin:height - margin, margin] = 0
    for frac in (0.25, 0.5, 0.75, 1.0):
        y = int(height - margin - frac * (height - 2 * margin))
        img[y, margin:width - margin:4] = 180
    slot = (width - 2 * margin) / max(n, 1)
    for g, (_, values) in enumerate(groups):
        bw = slot * 0.8 / max(len(values), 1)
        for k, v in enumerate(values):
            if v is None or not np.isfinite(v):
                continue
            x0 = int(margin + g * slot + slot * 0.1 + k * bw)
            top = int(height - margin - v * (height - 2 * margin))
            img[top:height - margin, x0:int(x0 + bw) - 1] = colors[k % len(colors)]
    Path(path).write_bytes(encode_png(img))


def encode_png(img: np.ndarray) -> bytes:
    """RGB uint8 (H, W, 3) to PNG bytes (zlib + CRC, no imaging library)."""
    height, width = img.shape[:2]
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(height))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def write_outputs(policy_dir: Path, result: dict, name: str, stem: str = "eval") -> None:
    policy_dir = Path(policy_dir)
    title = f"# Evaluation of {name}\n\n"
    if result.get("hold_first_s", 0.0) > 0.0:
        mode = ("its cell's stair mode already on or off" if result.get("hold_keeps_stair_mode")
                else "stair mode off")
        title += (f"Every trial first held position for {result['hold_first_s']:g} s with {mode}, "
                  "then got its cell's goal and stair mode (`--hold-first-s`).\n\n")
    if result.get("spawn_yaw_rad") is not None:
        title += (f"Every step trial spawned turned {result['spawn_yaw_rad']:g} rad from facing "
                  "the step, either side (`--spawn-yaw-rad`; the paper: within 0.1 rad).\n\n")
    (policy_dir / f"{stem}.json").write_text(json.dumps(result, indent=2) + "\n")
    (policy_dir / f"{stem}.md").write_text(title + markdown_table(result, name)
                                        + f"\nPlot: {stem}.png (groups = cells left to right: "
                                        "step heights then other terrains; blue = bool on, "
                                        "orange = bool off; grid lines at 25/50/75/100 %).\n")
    heights = sorted({c["height_m"] for c in result["cells"] if c["height_m"] is not None})
    groups = []
    for h in heights + [None]:
        values = []
        for mode in (True, False):
            cell = next((c for c in result["cells"] if c["stair_mode"] == mode and c["height_m"] == h), None)
            values.append(cell["success_rate"] if cell else float("nan"))
        groups.append((str(h), values))
    write_png_bars(policy_dir / f"{stem}.png", groups)


def run(args) -> int:
    def progress(cell):
        if not args.json:
            print(f"[eval] {cell['terrain']} h={cell['height_m']} stair_mode={cell['stair_mode']}: "
                  f"{100 * cell['success_rate']:.1f}% ({cell['trials']} trials, {cell['wall_s']} s)",
                  file=sys.stderr, flush=True)

    if args.turn_in_place is not None:
        return run_turn(args)
    variants = [flag for flag, given in (
        ("--spawn-yaw-rad", args.spawn_yaw_rad is not None),
        ("--hold-first-s", args.hold_first_s > 0.0),
        ("--thigh-contact-continues", args.thigh_contact_continues),
        ("--disturbed", args.disturbed is not None)) if given]
    if len(variants) > 1:
        print(f"ascento eval: {' and '.join(variants)} are variants of the protocol; run "
              "them one at a time", file=sys.stderr)
        return 2
    heights = STEP_HEIGHTS_M if args.heights is None else tuple(args.heights)
    per_trial = [] if args.per_trial is not None else None
    try:
        if args.per_trial is not None and not args.per_trial.parent.is_dir():
            raise FileNotFoundError(f"--per-trial: no folder {args.per_trial.parent}")
        result = run_protocol(args.policy, args.trials, args.seed, heights,
                              include_other=not args.no_other, progress=progress,
                              low_base_support_reach_m=args.low_base_support_reach_m,
                              hold_first_s=args.hold_first_s,
                              hold_keeps_stair_mode=args.hold_keeps_stair_mode,
                              per_trial=per_trial, spawn_yaw_rad=args.spawn_yaw_rad,
                              thigh_contact_ends_trial=(False if args.thigh_contact_continues
                                                        else None),
                              disturbed=disturbed_names(args.disturbed))
    except (ContractError, FileNotFoundError, ValueError) as error:
        print(f"ascento eval: {error}", file=sys.stderr)
        return 2
    if per_trial is not None:
        rows = write_per_trial_csv(args.per_trial, per_trial)
        print(f"[eval] {rows} trials written to {args.per_trial}", file=sys.stderr)
    if result["stair_mode_note"]:
        print(f"[eval] {args.policy}: {result['stair_mode_note']}", file=sys.stderr)
    hold_first = args.hold_first_s > 0.0
    oblique = args.spawn_yaw_rad is not None
    # One variant of the protocol at a time, each with its own files and record key.
    stem, key = (("eval_hold_first", "hold_first") if hold_first else
                 ("eval_spawn_yaw", "spawn_yaw") if oblique else
                 ("eval_thigh_continues", "thigh_contact_continues")
                 if args.thigh_contact_continues else
                 disturbed_stem_and_key(args.disturbed) if args.disturbed is not None else
                 ("eval", None))
    if not args.no_write:
        write_outputs(args.policy, result, Path(args.policy).name, stem=stem)
        if args.record:
            from ascento_train.export import update_evaluation
            record = {"cells": result["cells"], "trials": result["trials"], "seed": result["seed"]}
            if hold_first:
                record["hold_first_s"] = args.hold_first_s
            if oblique:
                record["spawn_yaw_rad"] = args.spawn_yaw_rad
            if args.disturbed is not None:
                record["disturbances"] = result["disturbances"]
            update_evaluation(args.policy, record, key=key)
    if args.json:
        print(json.dumps(result))
    else:
        print(markdown_table(result, Path(args.policy).name))
    return 0


def run_turn(args) -> int:
    def progress(cell):
        if not args.json:
            print(f"[eval] turn in place e={cell['heading_error_rad']:g} rad stair_mode="
                  f"{cell['stair_mode']}: stayed {100 * cell['stayed_rate']:.1f}%, turned "
                  f"{100 * cell['turned_rate']:.1f}% ({cell['trials']} trials, {cell['wall_s']} s)",
                  file=sys.stderr, flush=True)

    # The protocol's options that the probe has no use for: refused, not silently ignored.
    unused = [flag for flag, given in (
        ("--per-trial", args.per_trial is not None), ("--hold-first-s", args.hold_first_s > 0.0),
        ("--hold-keeps-stair-mode", args.hold_keeps_stair_mode),
        ("--spawn-yaw-rad", args.spawn_yaw_rad is not None),
        ("--thigh-contact-continues", args.thigh_contact_continues),
        ("--disturbed", args.disturbed is not None),
        ("--heights", args.heights is not None), ("--no-other", args.no_other)) if given]
    if unused:
        print(f"ascento eval: --turn-in-place does not take {', '.join(unused)} (it runs on "
              "the other-terrains tiles only)", file=sys.stderr)
        return 2
    try:
        result = run_turn_in_place(args.policy, args.turn_in_place, args.trials, args.seed,
                                   progress=progress,
                                   low_base_support_reach_m=args.low_base_support_reach_m)
    except (ContractError, FileNotFoundError, ValueError) as error:
        print(f"ascento eval: {error}", file=sys.stderr)
        return 2
    name = Path(args.policy).name
    if not args.no_write:
        (Path(args.policy) / "eval_turn.json").write_text(json.dumps(result, indent=2) + "\n")
        (Path(args.policy) / "eval_turn.md").write_text(
            f"# Turn in place: {name}\n\n" + turn_in_place_table(result, name))
        if args.record:
            from ascento_train.export import update_evaluation
            update_evaluation(args.policy, {"cells": result["turn_in_place"],
                                            "trials": result["trials"], "seed": result["seed"]},
                              key="turn_in_place")
    print(json.dumps(result) if args.json else turn_in_place_table(result, name))
    return 0


def disturbed_names(given) -> tuple:
    """``--disturbed``'s names: none given = all; None = the option was not given."""
    if given is None:
        return ()
    return ordered_disturbances(given) if given else DISTURBANCES


def disturbed_stem_and_key(given) -> tuple[str, str]:
    names = disturbed_names(given)
    if names == DISTURBANCES:
        return "eval_disturbed", "disturbed"
    return "eval_disturbed_" + "_".join(names), "disturbed_" + "_".join(names)


def add_protocol_arguments(parser, *, trials: int, heights_m) -> None:
    """The protocol's options, shared by ``ascento eval`` and ``ascento select``."""
    parser.add_argument("--trials", type=int, default=trials, help="trials per cell")
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--heights", type=float, nargs="*", default=None,
                        help=f"step heights, m (default {' '.join(f'{h:g}' for h in heights_m)})")
    parser.add_argument("--no-other", action="store_true", help="skip the other-terrains cells")
    parser.add_argument("--low-base-support-reach-m", type=float, default=None,
                        help="the low-base fall check's reach (task.low_base_support_reach_m; "
                        "default: config/train.yaml's; 0 = the rule actors up to v5 were "
                        "measured with)")
    parser.add_argument("--hold-first-s", type=float, default=0.0,
                        help="every trial first holds position for this long with stair mode "
                        "off (goal at the spawn), then gets its cell's goal and stair mode and "
                        "the 6 s: the demo's and an operator's order of commands (0 = the "
                        "paper's protocol)")
    parser.add_argument("--hold-keeps-stair-mode", action="store_true",
                        help="with --hold-first-s: the cell's stair mode holds from the start, "
                        "only the goal changes at the go")
    parser.add_argument("--spawn-yaw-rad", type=float, default=None, metavar="RAD",
                        help="every step trial spawns turned this far from facing the step, "
                        "either side (the paper: within 0.1 rad): a robot lined up by eye, or "
                        "one that turned while it held")
    parser.add_argument("--thigh-contact-continues", action="store_true",
                        help="a thigh touching the terrain does not end a trial, only the "
                        "base's contact, tilt, low base do (legged_gym's standard rule, which "
                        "the paper's setup is built on; default: config/train.yaml's "
                        "task.terminate_on_thigh_contact, true). Trials whose thigh touched "
                        "are counted either way (thigh_touched_rate)")
    parser.add_argument("--disturbed", nargs="*", default=None, choices=DISTURBANCES,
                        metavar="KIND",
                        help="the actor meets training's disturbances: 'noise' (uniform "
                        "observation noise), 'delay' (the one-step, 20 ms delay in half the "
                        "steps), 'pushes' (random pushes of the base); none named = all three "
                        "(config/train.yaml's randomization section): the conditions a real "
                        "robot adds. A variant of the protocol (files eval_disturbed[_KIND...].*)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("eval", help="evaluate an exported actor (paper protocol)",
                                   description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", type=Path, required=True, help="exported actor folder")
    add_protocol_arguments(parser, trials=2000, heights_m=STEP_HEIGHTS_M)
    parser.add_argument("--no-write", action="store_true", help="do not write eval.* files")
    parser.add_argument("--record", action="store_true",
                        help="also store the results in metadata.json's evaluation record")
    parser.add_argument("--per-trial", type=Path, default=None, metavar="CSV",
                        help="also write one row per trial (goal direction and distance at the "
                        "spawn, distance left after each second, path length, end state)")
    parser.add_argument("--turn-in-place", type=float, nargs="+", default=None, metavar="RAD",
                        help="instead of the protocol: hold position with the goal heading "
                        "this far away (the yaw stick alone), stair mode off and on, --trials "
                        "per row (writes eval_turn.md/json; --record stores it as "
                        "turn_in_place)")
    parser.set_defaults(func=run)
