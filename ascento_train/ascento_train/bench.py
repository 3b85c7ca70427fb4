"""``ascento bench train``: environment throughput vs raw physics on the same batch.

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
    # Time inside the physics call of each env step: the raw physics of exactly this batch
    # (same states, controls, substeps), without the task logic around it.
    inner = {"s": 0.0}
    step = physics.step

    def timed_step(ctrl, substeps, active=None):
        t = time.perf_counter()
        step(ctrl, substeps, active)
        inner["s"] += time.perf_counter() - t

    physics.step = timed_step
    controls = []
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
        controls.append(env.decode_actions(a.numpy().astype(np.float64))[1])
    env_s = time.perf_counter() - t0
    physics.step = step
    # Cross-check: replay the recorded controls from the start state without task logic
    # (no resets there, so fallen robots stay down: a rougher comparison).
    physics._state = start_state
    t0 = time.perf_counter()
    for ctrl in controls:
        physics.step(ctrl, env.decimation)
    replay_s = time.perf_counter() - t0
    env_rate = steps * num_envs / env_s
    raw_rate = steps * num_envs / inner["s"]
    return {"num_envs": num_envs, "steps": steps, "substeps": env.decimation,
            "physics_threads": config.sim.physics_threads, "build_s": round(build_s, 2),
            "env_steps_per_s": round(env_rate, 1),
            "raw_physics_policy_steps_per_s": round(raw_rate, 1),
            "ratio": round(env_rate / raw_rate, 3),
            "replay_physics_policy_steps_per_s": round(steps * num_envs / replay_s, 1)}


def run(args) -> int:
    result = measure(args.num_envs, args.steps, seed=args.seed, threads=args.threads)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:32s} {value}")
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
