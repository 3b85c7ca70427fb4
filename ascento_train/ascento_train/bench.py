"""``ascento bench train``: environment throughput vs raw physics on the same batch.
``ascento bench eval``: one cell of the paper's protocol, its wall time against the physics in it.

``env_steps_per_s``: policy steps per second of the full task (action decoding, physics, state
read-out, rewards, terminations, resets, curriculum, observations with noise and delay, critic
terrain scan). ``raw_physics_policy_steps_per_s``: the same batch from the same start state,
stepped with the same controls and the same substeps, with no task logic: the time spent inside
the physics call of each env step. Their ratio is the share of the time spent in physics
(target >= 0.7). ``replay_physics_policy_steps_per_s`` replays the recorded controls from the
start state without resets (a cross-check; fallen robots stay down there).
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch


def measure(num_envs: int = 512, steps: int = 100, warmup: int = 20, seed: int = 0,
            threads: int | None = None) -> dict:
    from ascento_train.config import load_train_config
    from ascento_train.env import AscentoStairEnv

    torch.set_num_threads(1)
    overrides = {"ppo": {"num_envs": num_envs}, "run": {"seed": seed}}
    if threads:
        overrides["sim"] = {"physics_threads": threads}
    config = load_train_config(overrides=overrides)
    t0 = time.perf_counter()
    env = AscentoStairEnv(config)
    build_s = time.perf_counter() - t0
    rng = np.random.default_rng(seed)
    # A mild random policy: the robots move and some fall, as early in training.
    for _ in range(warmup):
        env.step(torch.from_numpy(rng.normal(0, 0.3, (num_envs, 6)).astype(np.float32)))
    physics = env.physics
    start_state = physics._state.copy()
    actions = [torch.from_numpy(rng.normal(0, 0.3, (num_envs, 6)).astype(np.float32))
               for _ in range(steps)]
    # Time inside the physics call of each env step (the backend's own counter): the raw
    # physics of exactly this batch (same states, controls, substeps), without the task logic.
    physics_s0 = physics.step_wall_s
    controls = []
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
        controls.append(env.decode_actions(a.numpy().astype(np.float64))[1])
    env_s = time.perf_counter() - t0
    inner_s = physics.step_wall_s - physics_s0
    # Cross-check: replay the recorded controls from the start state without task logic
    # (no resets there, so fallen robots stay down: a rougher comparison).
    physics._state = start_state
    t0 = time.perf_counter()
    for ctrl in controls:
        physics.step(ctrl, env.decimation)
    replay_s = time.perf_counter() - t0
    env_rate = steps * num_envs / env_s
    raw_rate = steps * num_envs / inner_s
    return {"num_envs": num_envs, "steps": steps, "substeps": env.decimation,
            "physics_threads": config.sim.physics_threads, "build_s": round(build_s, 2),
            "env_steps_per_s": round(env_rate, 1),
            "raw_physics_policy_steps_per_s": round(raw_rate, 1),
            "ratio": round(env_rate / raw_rate, 3),
            "replay_physics_policy_steps_per_s": round(steps * num_envs / replay_s, 1)}


# The training issue's target for one 2000-trial cell of `./run eval` on the 2-core CPU host.
EVAL_CELL_TARGET_S = 60.0
EVAL_TARGET_TRIALS = 2000


def measure_eval(policy_dir, trials: int = EVAL_TARGET_TRIALS, terrain: str = "other",
                 height_m: float | None = None, stair_mode: bool = True, disturbed=(),
                 seed: int = 12345, by_kind: bool = True, probe_steps: int = 100) -> dict:
    """One protocol cell exactly as ``./run eval`` runs it (same env, same seed), timed.

    ``cell_wall_s`` is the cell's loop (what eval prints); ``physics_s`` the part of it inside
    the physics calls; ``task_s`` the rest (policy, observations, rewards, bookkeeping).
    ``physics_us_per_env_step`` is physics_s x threads / env physics steps: one core's cost
    of one 2 ms step of one robot. ``physics_floor_at_target_trials_s`` scales physics_s to a
    2000-trial cell: no change to the task logic can take that cell under it on this host.
    With ``by_kind`` (other terrains only) a second, smaller env of the same tiles runs
    ``probe_steps`` policy steps and then times each terrain kind's envs alone on one thread:
    where the physics' time goes.
    """
    from pathlib import Path

    from ascento_train.config import ordered_disturbances
    from ascento_train.evaluate import cell_terrains, EvalTiles, evaluate_cell, evaluation_config
    from ascento_train.export import load_exported

    if terrain not in ("other", "step"):
        raise ValueError(f"terrain must be 'other' or 'step', got {terrain!r}")
    if terrain == "step" and not (height_m and height_m > 0.0):
        raise ValueError(f"a step cell needs --height-m > 0, got {height_m}")
    if trials < 1:
        raise ValueError(f"--trials must be >= 1, got {trials}")
    torch.set_num_threads(1)
    policy, contract = load_exported(Path(policy_dir))
    config = evaluation_config(contract)
    disturbed = ordered_disturbances(disturbed)
    t0 = time.perf_counter()
    cell = evaluate_cell(policy, contract, config, terrain, height_m if terrain == "step" else None,
                         stair_mode, trials, seed, disturbed=disturbed)
    total_s = time.perf_counter() - t0
    threads = config.sim.physics_threads
    physics_s, wall_s = cell["physics_s"], cell["wall_s"]
    steps = cell["physics_env_steps"]
    floor_s = physics_s * EVAL_TARGET_TRIALS / trials
    result = {"policy": str(policy_dir), "terrain": cell["terrain"], "height_m": cell["height_m"],
              "stair_mode": bool(stair_mode), "disturbed": list(disturbed), "trials": trials,
              "physics_threads": threads, "setup_s": round(total_s - wall_s, 2),
              "cell_wall_s": wall_s, "physics_s": physics_s,
              "task_s": round(wall_s - physics_s, 2),
              "physics_share": round(physics_s / wall_s, 3) if wall_s > 0 else None,
              "physics_env_steps": steps,
              "physics_us_per_env_step": round(1e6 * physics_s * threads / steps, 2) if steps else None,
              "cell_wall_at_target_trials_s": round(wall_s * EVAL_TARGET_TRIALS / trials, 1),
              "physics_floor_at_target_trials_s": round(floor_s, 1),
              "target_cell_wall_s": EVAL_CELL_TARGET_S,
              "success_rate": cell["success_rate"]}
    if by_kind and terrain == "other":
        terrains, stairs = cell_terrains(config, "other", None, seed)
        result["physics_us_per_env_step_by_kind"] = _physics_cost_by_kind(
            policy, contract, config, terrains, EvalTiles(terrains, stairs,
                                                          config.terrain.height_grid_resolution_m),
            stair_mode, seed, probe_steps)
    return result


def _physics_cost_by_kind(policy, contract, config, terrains, tiles, stair_mode, seed,
                          probe_steps: int, envs_per_tile: int = 5, repeats: int = 5) -> dict:
    """One thread's cost (us) of one 2 ms physics step of one robot, per terrain kind, from the
    states the actor has driven its robots to after ``probe_steps`` policy steps."""
    import mujoco
    from mujoco import rollout

    from ascento_train.env import AscentoStairEnv

    n = envs_per_tile * len(terrains)
    env = AscentoStairEnv(config, n, seed=seed, tiles=tiles, training=False, compute_critic=False,
                          initial_levels=np.arange(n) % len(terrains))
    env.stair_mode_override = 1.0 if stair_mode else 0.0
    env.reset()
    obs = env.get_observations()["policy"]
    clip = contract.action_clip
    with torch.inference_mode():
        for _ in range(probe_steps):
            actions = torch.clamp(policy(obs), -clip, clip)
            obs = env.step(actions)[0]["policy"]
    # The controls the envs hold now (their last targets), for every substep.
    held_ctrl = env.decode_actions(actions.numpy().astype(np.float64))[1]
    physics = env.physics
    kinds = np.array([terrains[level].kind for level in env.curriculum.levels])
    substeps = env.decimation
    data = [mujoco.MjData(physics.models[0])]
    cost = {}
    for kind in sorted(set(kinds)):
        ids = np.flatnonzero(kinds == kind)
        state = np.ascontiguousarray(physics._state[ids])
        ctrl = np.ascontiguousarray(np.repeat(held_ctrl[ids, None, :], substeps, axis=1))
        models = [physics.models[i] for i in ids]
        t = time.perf_counter()
        for _ in range(repeats):
            rollout.rollout(models, data, state, ctrl, skip_checks=True, nstep=substeps)
        cost[kind] = round(1e6 * (time.perf_counter() - t) / (repeats * substeps * ids.size), 2)
    return cost


def run(args) -> int:
    result = measure(args.num_envs, args.steps, seed=args.seed, threads=args.threads)
    _print(result, args.json)
    return 0


def _print(result: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:36s} {value}")


def run_eval(args) -> int:
    from ascento_train.evaluate import disturbed_names

    result = measure_eval(args.policy, args.trials, "other" if args.height_m is None else "step",
                          args.height_m, args.stair_mode == "on", disturbed_names(args.disturbed),
                          args.seed, by_kind=not args.no_by_kind)
    _print(result, args.json)
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("train", help="training env throughput vs raw physics",
                                   description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-envs", type=int, default=512)
    parser.add_argument("--steps", type=int, default=100, help="policy steps timed")
    parser.add_argument("--threads", type=int, default=None, help="physics threads (config)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def add_eval_parser(subparsers) -> None:
    from ascento_train.config import DISTURBANCES

    parser = subparsers.add_parser("eval", help="one eval cell's wall time vs its physics",
                                   description=measure_eval.__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", required=True, help="exported actor folder")
    parser.add_argument("--trials", type=int, default=EVAL_TARGET_TRIALS)
    parser.add_argument("--height-m", type=float, default=None,
                        help="a single-step cell of this height (default: the other-terrains cell)")
    parser.add_argument("--stair-mode", choices=("on", "off"), default="on")
    parser.add_argument("--disturbed", nargs="*", default=None, choices=DISTURBANCES,
                        metavar="KIND", help="as ./run eval --disturbed (none named = all three)")
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--no-by-kind", action="store_true",
                        help="skip the per-terrain-kind physics cost probe")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run_eval)
