"""Warm start for fine-tuning an actor that spins in place: a checkpoint transform.

Every actor up to ``ascento_stairs_v9`` learned to turn in place at ~14 rad/s (docs/training.md):
the wheel outputs sit near +-3 (the action clip, i.e. +-30 rad/s targets) in opposite
directions, and the navigation is built on the spin. A yaw-rate penalty alone barely moves a
policy whose wheel actions are saturated (clipped samples earn no advantage). This transform
measures the actor's mean wheel differential in hold-position episodes on flat ground, removes
it from the last layer's wheel biases (left - d, right + d), and switches reward #2 (pos_bias)
back on, so that PPO relearns driving to a goal from a balancing, non-spinning start.

    python -m ascento_train.warm_start --checkpoint IN.pt --out OUT.pt [--envs 64]

It prints the differential it removed and the mean |yaw rate| before and after.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

def last_layer_bias_key(actor_state: dict) -> str:
    """The bias of the MLP's output layer (``mlp.<highest index>.bias``)."""
    indices = [int(k.split(".")[1]) for k in actor_state if k.startswith("mlp.") and
               k.endswith(".bias")]
    if not indices:
        raise ValueError("actor_state_dict has no mlp.<i>.bias: not an rsl_rl MLPModel actor")
    return f"mlp.{max(indices)}.bias"


def _hold_rollout(checkpoint: dict, wheels: tuple[int, int], num_envs: int, steps: int,
                  seed: int) -> tuple[float, float]:
    """Mean raw wheel differential (left - right) / 2 and mean |yaw rate| in hold episodes on the
    flat tile, deterministic actor (the exported path: normalizer + mean)."""
    from ascento_train.config import TrainConfig
    from ascento_core.config import load_config
    from ascento_train.env import AscentoStairEnv
    from ascento_train.evaluate import EvalTiles, cell_terrains
    from ascento_train.export import actor_module_from_checkpoint

    config = load_config(TrainConfig, checkpoint["config"])
    config.task.hold_position_fraction = 1.0
    config.task.hold_then_go_fraction = 0.0
    config.terrain.column_env_weights = []
    config.terrain.column_min_levels = []
    terrains, stairs = cell_terrains(config, "other", None, seed)
    tiles = EvalTiles(terrains, stairs, config.terrain.height_grid_resolution_m)
    # The slope column's level 0: the flat tile.
    env = AscentoStairEnv(config, num_envs, seed=seed, tiles=tiles, training=False,
                          compute_critic=False, initial_levels=np.zeros(num_envs, dtype=np.int64))
    env.reset()
    actor = actor_module_from_checkpoint(checkpoint)
    left, right = wheels
    clip = config.actions.clip
    obs = env.get_observations()["policy"]
    differential, yaw_rate = [], []
    with torch.inference_mode():
        for k in range(steps):
            raw = actor(obs)
            if k >= steps // 4:  # after the start transient
                a = raw.numpy()
                differential.append(0.5 * (a[:, left] - a[:, right]))
                yaw_rate.append(np.abs(env.physics.qvel[:, 5]))
            obs = env.step(torch.clamp(raw, -clip, clip))[0]["policy"]
    return float(np.mean(differential)), float(np.mean(yaw_rate))


def remove_wheel_spin(checkpoint: dict, num_envs: int = 64, steps: int = 200,
                      seed: int = 1) -> dict:
    """Returns a report; edits ``checkpoint`` in place."""
    from ascento_core.robot import load_robot

    names = list(load_robot().joint_names)
    left, right = names.index("left_wheel"), names.index("right_wheel")
    before_d, before_yaw = _hold_rollout(checkpoint, (left, right), num_envs, steps, seed)
    bias = checkpoint["actor_state_dict"][last_layer_bias_key(checkpoint["actor_state_dict"])]
    bias[left] -= before_d
    bias[right] += before_d
    after_d, after_yaw = _hold_rollout(checkpoint, (left, right), num_envs, steps, seed)
    checkpoint["pos_bias"] = {"history": [], "active": True}
    return {"removed_differential": before_d, "differential_after": after_d,
            "yaw_rate_abs_mean_before_rad_s": before_yaw,
            "yaw_rate_abs_mean_after_rad_s": after_yaw, "pos_bias_active": True}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ascento_train.warm_start",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--envs", type=int, default=64, help="hold episodes measured")
    args = parser.parse_args(argv)
    if args.out.resolve() == args.checkpoint.resolve():
        parser.error("--out must differ from --checkpoint (the original stays as it was)")
    torch.set_num_threads(1)
    checkpoint = torch.load(args.checkpoint, map_location="cpu", weights_only=False)
    report = remove_wheel_spin(checkpoint, args.envs)
    checkpoint.setdefault("warm_start", []).append({"transform": "remove_wheel_spin",
                                                    "source": str(args.checkpoint), **report})
    torch.save(checkpoint, args.out)
    print(f"[warm_start] {args.out}: wheel differential {report['removed_differential']:+.3f} "
          f"removed (after: {report['differential_after']:+.3f}); mean |yaw rate| in hold "
          f"episodes {report['yaw_rate_abs_mean_before_rad_s']:.2f} -> "
          f"{report['yaw_rate_abs_mean_after_rad_s']:.2f} rad/s; reward #2 switched back on")
    return 0


if __name__ == "__main__":
    sys.exit(main())
