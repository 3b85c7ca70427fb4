"""``ascento train``: PPO (rsl_rl) with the asymmetric actor-critic on the batched stair task.

Progress line per iteration (success per terrain column, curriculum level), CSV + TensorBoard
logs and resumable checkpoints under ``--run-dir`` (default ``runs/<name>``). SIGINT/SIGTERM
write a checkpoint before exiting; ``--resume`` continues from one (a killed run resumes).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from ascento_core.config import ConfigError
from ascento_core.observation import ACTOR_TERMS, observation_size

from ascento_train.config import TrainConfig, load_train_config
from ascento_train.rewards import ColumnPosBiasSwitch

CHECKPOINT_NAME = "checkpoint.pt"


def rsl_rl_config(config: TrainConfig) -> dict:
    p = config.ppo
    return {
        "algorithm": {
            "class_name": "rsl_rl.algorithms:PPO",
            "num_learning_epochs": p.num_learning_epochs, "num_mini_batches": p.num_mini_batches,
            "clip_param": p.clip_param, "gamma": p.gamma, "lam": p.lam,
            "value_loss_coef": p.value_loss_coef, "entropy_coef": p.entropy_coef,
            "learning_rate": p.learning_rate, "max_grad_norm": p.max_grad_norm,
            "schedule": "adaptive", "desired_kl": p.desired_kl, "rnd_cfg": None,
            "symmetry_cfg": None,
        },
        "actor": {
            "class_name": "rsl_rl.models:MLPModel", "hidden_dims": list(p.actor_hidden_dims),
            "activation": p.activation, "obs_normalization": True,
            "distribution_cfg": {"class_name": "rsl_rl.modules:GaussianDistribution",
                                 "init_std": p.init_noise_std, "std_type": "scalar",
                                 # rsl_rl clamps the learned std into this range when sampling
                                 "std_range": [max(p.min_action_std, 1e-6), 1e6]},
        },
        "critic": {
            "class_name": "rsl_rl.models:MLPModel", "hidden_dims": list(p.critic_hidden_dims),
            "activation": p.activation, "obs_normalization": True,
        },
        # Asymmetric actor-critic: the actor sees "policy" (27, noisy, delayed), the critic
        # "critic" (noise-free actor terms + privileged terms, or only the former when ablated).
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "num_steps_per_env": p.num_steps_per_env,
        "multi_gpu": None,
    }


def build_algorithm(env, config: TrainConfig):
    from rsl_rl.algorithms import PPO

    return PPO.construct_algorithm(env.get_observations(), env, rsl_rl_config(config), "cpu")


def effective_action_std(alg, config: TrainConfig) -> np.ndarray:
    """The std the actor samples with, per action (the learned parameter, clamped from below
    by ``ppo.min_action_std``)."""
    param = alg.get_policy().distribution.std_param.detach().numpy()
    return np.maximum(param, max(config.ppo.min_action_std, 1e-6))


def _rounded(values) -> list[float]:
    return [round(float(v), 3) for v in values]


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=5)
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "ascento_train",
                                "ascento_core"], capture_output=True, text=True,
                               cwd=Path(__file__).resolve().parent, timeout=5)
        return out.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def observation_layout() -> list[dict]:
    return [t.as_dict() for t in ACTOR_TERMS]


# Short names for the console line's stairs fall causes (env.TERMINATION_CAUSES).
CAUSE_LABELS = {"base_contact": "base", "thigh_contact": "thigh", "tilt": "tilt",
                "low_base": "low"}


class RunStats:
    """Per-column success rates and the fall fraction (last finished full-length episodes),
    fall causes and episode sums (all finished episodes) for logging."""

    def __init__(self, num_columns: int, window: int = 200):
        self.window = window
        self.success = [[] for _ in range(num_columns)]
        self.sums: dict[str, list[float]] = {}
        self.falls = []
        self.lengths = []
        self.yaw_rates = []
        self.causes: list[list[int]] = [[] for _ in range(num_columns)]  # -1 = no fall

    def add(self, episodes: dict) -> None:
        self.lengths.extend(episodes["length_s"].tolist())
        del self.lengths[:-self.window * 4]
        self.yaw_rates.extend(episodes["yaw_rate_abs_mean_rad_s"].tolist())
        del self.yaw_rates[:-self.window * 4]
        full = episodes["full"]
        for column, ok in zip(episodes["column"][full], episodes["success"][full]):
            lst = self.success[int(column)]
            lst.append(float(ok))
            del lst[:-self.window]
        for name, values in episodes["sums"].items():
            lst = self.sums.setdefault(name, [])
            lst.extend(values.tolist())
            del lst[:-self.window * 4]
        # Over full-length episodes, like success: the episodes cut short by the randomized
        # start of a (resumed) run end mostly on time-outs and would log a fall fraction near 0.
        self.falls.extend(episodes["fell"][full].astype(float).tolist())
        del self.falls[:-self.window * 4]
        for column, cause in zip(episodes["column"], episodes["cause"]):
            lst = self.causes[int(column)]
            lst.append(int(cause))
            del lst[:-self.window]

    def fall_causes(self, columns: list[int]) -> dict[str, float]:
        """Share of the last episodes on ``columns`` that ended with each cause
        (``env.TERMINATION_CAUSES``), over all of those episodes."""
        from ascento_train.env import TERMINATION_CAUSES

        ended = np.array([c for col in columns for c in self.causes[col]], dtype=np.int64)
        if ended.size == 0:
            return {}
        return {name: float((ended == i).mean()) for i, name in enumerate(TERMINATION_CAUSES)}

    def mean_episode_sums(self) -> dict[str, float]:
        """Each reward term's mean episode sum over the last finished episodes (all of them,
        falls and cut-short episodes included): which terms the policy earns and pays, as
        legged_gym's ``Episode/rew_*``."""
        return {name: float(np.mean(values)) for name, values in self.sums.items() if values}

    def success_rates(self) -> list[float]:
        return [float(np.mean(s)) if s else float("nan") for s in self.success]


def save_checkpoint(path: Path, alg, env, state: dict, config: TrainConfig) -> None:
    body = alg.save()
    body.update({
        "iter": state["iteration"], "env_steps": state["env_steps"],
        "wall_time_s": state["wall_time_s"], "curriculum": env.curriculum.state_dict(),
        "pos_bias": env.pos_bias_switch.state_dict(), "config": config.to_dict(),
        "observation_terms": observation_layout(), "critic_size": env.critic_size,
        "contract_fingerprint": env.contract.fingerprint, "counters": dict(env.counters),
        "git_commit": state.get("git_commit") or git_commit(),
    })
    tmp = path.with_suffix(".tmp")
    torch.save(body, tmp)
    os.replace(tmp, path)


SNAPSHOT_DIR = "snapshots"


def snapshot_path(run_dir: Path, iteration: int) -> Path:
    folder = Path(run_dir) / SNAPSHOT_DIR
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"checkpoint_{iteration:06d}.pt"


def load_checkpoint(path: Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=False)


def checkpoint_file_record(path: Path, checkpoint: dict) -> dict:
    """Which checkpoint file a derived one came from: path, SHA-256 and iteration."""
    import hashlib

    return {"path": str(path), "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest(),
            "iteration": int(checkpoint["iter"])}


def trained_with_time_left(checkpoint: dict) -> bool:
    """Whether the checkpoint's critic was trained with ``critic_inputs.time_left``."""
    return bool((checkpoint.get("config") or {}).get("critic_inputs", {}).get("time_left", False))


def adds_time_left_to_critic(checkpoint: dict, env) -> bool:
    """Whether this resume turns ``critic_inputs.time_left`` on for a checkpoint trained
    without it (its critic then gets one input more, widened by ``widen_critic_for_time_left``)."""
    return (env.cfg.critic_inputs.time_left and not trained_with_time_left(checkpoint)
            and checkpoint.get("critic_size") == env.critic_size - 1)


# Statistics of the time left (in units of T) over uniformly spread episode progress: U(0, 1).
TIME_LEFT_MEAN = 0.5
TIME_LEFT_VAR = 1.0 / 12.0


def widen_critic_for_time_left(checkpoint: dict) -> None:
    """Adds the input ``time_left`` (appended last) to a checkpoint's critic, in place, so that
    its value is unchanged at the start: a zero column in the first layer (and in Adam's moments
    of that weight), the normalizer at U(0, 1)'s mean and variance (its count is the whole run's
    samples, so it would barely move from 0 / 1 on its own)."""
    size = int(checkpoint["critic_size"])
    state = checkpoint["critic_state_dict"]
    layers = sorted(int(k.split(".")[1]) for k in state
                    if k.startswith("mlp.") and k.endswith(".weight"))
    if not layers:
        raise ValueError("critic_state_dict has no mlp.<i>.weight: not an rsl_rl MLPModel critic")
    key = f"mlp.{layers[0]}.weight"
    weight = state[key]
    if weight.shape[1] != size:
        raise ValueError(f"critic {key} has {weight.shape[1]} inputs, the checkpoint says {size}")

    def with_column(tensor, value):
        column = torch.full((tensor.shape[0], 1), float(value), dtype=tensor.dtype)
        return torch.cat([tensor, column], dim=1)

    state[key] = with_column(weight, 0.0)
    stats = {"_mean": TIME_LEFT_MEAN, "_var": TIME_LEFT_VAR, "_std": TIME_LEFT_VAR ** 0.5}
    for name, value in stats.items():
        found = [k for k in state if k.endswith(f"obs_normalizer.{name}")]
        if len(found) != 1 or state[found[0]].shape != (1, size):
            raise ValueError(f"critic normalizer '{name}' of shape (1, {size}) not found: {found}")
        state[found[0]] = with_column(state[found[0]], value)
    moments = [s for s in checkpoint["optimizer_state_dict"]["state"].values()
               if tuple(s["exp_avg"].shape) == tuple(weight.shape)]
    if len(moments) != 1:
        raise ValueError(f"expected one optimizer state of shape {tuple(weight.shape)} (the "
                         f"critic's first layer), found {len(moments)}")
    for name in ("exp_avg", "exp_avg_sq"):
        moments[0][name] = with_column(moments[0][name], 0.0)
    checkpoint["critic_size"] = size + 1


def check_resume_compatible(checkpoint: dict, env, path: Path, fresh_critic: bool = False) -> None:
    if checkpoint.get("observation_terms") != observation_layout():
        raise ConfigError(f"{path}: the checkpoint's observation layout differs from this "
                          "code's contract; it cannot be resumed")
    if adds_time_left_to_critic(checkpoint, env):
        return
    if (trained_with_time_left(checkpoint) and not env.cfg.critic_inputs.time_left
            and not fresh_critic):
        # Dropping the input would need a narrower critic; the checkpoint's value relies on it.
        raise ConfigError(f"{path}: the checkpoint's critic was trained with "
                          f"critic_inputs.time_left: true, this config has it false (add "
                          f"--overlay ascento_train/config/critic_time_left.yaml, or "
                          f"--fresh-critic to keep the actor and start a new critic)")
    if checkpoint.get("critic_size") != env.critic_size and not fresh_critic:
        raise ConfigError(f"{path}: critic input size {checkpoint.get('critic_size')} differs "
                          f"from this config's {env.critic_size} (ablation switches changed? "
                          f"--fresh-critic keeps the actor and starts a new critic)")


def train(config: TrainConfig, run_dir: Path, resume: Path | None = None,
          iterations: int | None = None, quiet: bool = False,
          fresh_critic: bool = False) -> dict:
    """``fresh_critic`` (with ``resume``): keep the checkpoint's actor, curriculum and
    bookkeeping, start the critic and the optimizer anew (a fork into the ablation "no
    privileged info", whose critic has other inputs)."""
    from ascento_train.env import AscentoStairEnv

    torch.set_num_threads(config.run.torch_threads)
    torch.manual_seed(config.run.seed)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.json").write_text(json.dumps(config.to_dict(), indent=2) + "\n")
    env = AscentoStairEnv(config)
    alg = build_algorithm(env, config)
    # The commit of the code this process runs (taken at start, not at each save).
    commit = git_commit()
    state = {"iteration": 0, "env_steps": 0, "wall_time_s": 0.0}
    if resume is not None:
        checkpoint = load_checkpoint(resume)
        check_resume_compatible(checkpoint, env, resume, fresh_critic)
        if fresh_critic:
            alg.load(checkpoint, {"actor": True}, strict=True)
            print(f"[train] --fresh-critic: the actor from {resume}, a new critic "
                  f"({env.critic_size} inputs; the checkpoint's had "
                  f"{checkpoint.get('critic_size')}) and a new optimizer", flush=True)
        else:
            if adds_time_left_to_critic(checkpoint, env):
                widen_critic_for_time_left(checkpoint)
                print(f"[train] critic_inputs.time_left: the checkpoint's critic had "
                      f"{env.critic_size - 1} inputs; its first layer gets a zero column for "
                      f"the time left (the value is unchanged at the start), the normalizer "
                      f"mean {TIME_LEFT_MEAN} / var {TIME_LEFT_VAR:.4f}", flush=True)
            alg.load(checkpoint, None, strict=True)
        env.curriculum.load_state_dict(checkpoint["curriculum"])
        if env.curriculum.resized_on_load:
            saved, now = env.curriculum.resized_on_load
            print(f"[train] the checkpoint has {saved} envs, this run {now}: each env draws its "
                  f"curriculum level from the saved levels of its column", flush=True)
        if env.curriculum.reassigned_on_load:
            print(f"[train] column weights differ from the checkpoint's: "
                  f"{env.curriculum.reassigned_on_load} envs moved to another column and "
                  f"draw their levels from the saved levels of their new column", flush=True)
        if env.curriculum.raised_to_floor_on_load:
            print(f"[train] terrain.column_min_levels "
                  f"{env.curriculum.column_min_levels.tolist()}: "
                  f"{env.curriculum.raised_to_floor_on_load} envs were below their column's "
                  f"floor and start at it", flush=True)
        env.pos_bias_switch.load_state_dict(checkpoint["pos_bias"])
        if (isinstance(env.pos_bias_switch, ColumnPosBiasSwitch)
                and env.pos_bias_switch.restarted_from_single_switch):
            print(f"[train] the checkpoint has one reward #2 switch (active: "
                  f"{checkpoint['pos_bias']['active']}); rewards.pos_bias_per_column starts one "
                  f"per column, all on", flush=True)
        state = {"iteration": int(checkpoint["iter"]), "env_steps": int(checkpoint["env_steps"]),
                 "wall_time_s": float(checkpoint["wall_time_s"])}
        if checkpoint.get("git_commit") and checkpoint["git_commit"] != commit:
            commit = f"{checkpoint['git_commit']} then {commit}"
        env.reset()
        print(f"[train] resumed {resume} at iteration {state['iteration']} "
              f"({state['env_steps']} env steps, {state['wall_time_s']:.0f} s)", flush=True)
        print(f"[train] action std per joint {env.robot.joint_names}: learned "
              f"{_rounded(alg.get_policy().distribution.std_param.detach().numpy())}"
              f", sampled with {_rounded(effective_action_std(alg, config))} "
              f"(ppo.min_action_std {config.ppo.min_action_std})", flush=True)
    state["git_commit"] = commit
    env.randomize_episode_progress()
    # Iterations are counted from 0 over the whole run, so a resumed run stops where the
    # uninterrupted one would have.
    stop_at = iterations if iterations is not None else config.run.max_iterations
    stats = RunStats(env.tiles.num_columns)
    columns = config.terrain.columns
    stairs_columns = [i for i, c in enumerate(columns) if c in config.terrain.stairs_kinds]
    csv_path = run_dir / "progress.csv"
    names = [f"success_{i}_{c}" for i, c in enumerate(columns)] + \
            [f"level_{i}_{c}" for i, c in enumerate(columns)]
    header = ["iteration", "env_steps", "wall_time_s", "mean_reward_per_step",
              "episode_position_sum", "fall_fraction", "episode_length_s", "pos_bias_active",
              "action_std", "value_loss", "surrogate_loss", "learning_rate", "collect_s",
              "learn_s", *names, "yaw_rate_abs_mean_rad_s"]
    if csv_path.exists():
        with open(csv_path, newline="") as f:
            old_header = next(csv.reader(f), None)
        if old_header != header:
            # A run dir logged by another version: its rows keep their own header.
            kept = csv_path.with_name(f"progress.before_iteration_{state['iteration']}.csv")
            csv_path.rename(kept)
            print(f"[train] {csv_path} had other columns: kept as {kept}, new log started",
                  flush=True)
    new_csv = not csv_path.exists()
    csv_file = open(csv_path, "a", newline="")
    writer = csv.writer(csv_file)
    if new_csv:
        writer.writerow(header)
    try:
        from torch.utils.tensorboard import SummaryWriter
        tb = SummaryWriter(str(run_dir / "tb"))
    except ImportError:  # TensorBoard is optional: CSV always
        tb = None
    stop = {"flag": False}

    def on_signal(signum, frame):
        stop["flag"] = True
        print(f"[train] signal {signum}: checkpointing and stopping", flush=True)

    old_handlers = [signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)]
    obs = env.get_observations()
    alg.train_mode()
    last_save = time.monotonic()
    checkpoint_path = run_dir / CHECKPOINT_NAME
    result = {}
    try:
        while state["iteration"] < stop_at and not stop["flag"]:
            t0 = time.monotonic()
            rewards_sum = 0.0
            with torch.inference_mode():
                for _ in range(config.ppo.num_steps_per_env):
                    actions = alg.act(obs)
                    obs, rew, dones, extras = env.step(actions)
                    # No "time_outs" in extras: no bootstrapping on time-outs (finite horizon).
                    alg.process_env_step(obs, rew, dones, {})
                    rewards_sum += float(rew.mean())
                    if "episodes" in extras:
                        stats.add(extras["episodes"])
                collect_s = time.monotonic() - t0
                alg.compute_returns(obs)
            t1 = time.monotonic()
            torch.set_num_threads(config.run.learn_torch_threads)
            try:
                losses = alg.update()
            finally:
                torch.set_num_threads(config.run.torch_threads)
            learn_s = time.monotonic() - t1
            state["iteration"] += 1
            state["env_steps"] += env.num_envs * config.ppo.num_steps_per_env
            state["wall_time_s"] += time.monotonic() - t0
            if env.pos_bias_switch.consume_switch_event():
                print(f"[train] reward #2 (pos_bias) switched off at iteration "
                      f"{state['iteration']}: {env.pos_bias_switch.describe()}", flush=True)
            success = stats.success_rates()
            levels = env.curriculum.mean_level(env.tiles.num_columns).tolist()
            episode_sums = stats.mean_episode_sums()
            pos_sum = episode_sums.get("position", 0.0)
            falls = float(np.mean(stats.falls)) if stats.falls else float("nan")
            length_s = float(np.mean(stats.lengths)) if stats.lengths else float("nan")
            yaw_rate = float(np.mean(stats.yaw_rates)) if stats.yaw_rates else float("nan")
            std = float(effective_action_std(alg, config).mean())
            row = [state["iteration"], state["env_steps"], round(state["wall_time_s"], 2),
                   rewards_sum / config.ppo.num_steps_per_env, pos_sum, falls, length_s,
                   int(env.pos_bias_switch.active), std, losses.get("value", losses.get("value_function", float("nan"))),
                   losses.get("surrogate", float("nan")), alg.learning_rate, round(collect_s, 3),
                   round(learn_s, 3), *success, *levels, yaw_rate]
            writer.writerow(row)
            csv_file.flush()
            stairs_causes = stats.fall_causes(stairs_columns)
            if tb is not None:
                for name, share in stairs_causes.items():
                    tb.add_scalar(f"stairs_falls/{name}", share, state["env_steps"])
                tb.add_scalar("train/mean_reward_per_step", row[3], state["env_steps"])
                tb.add_scalar("train/episode_position_sum", pos_sum, state["env_steps"])
                tb.add_scalar("train/fall_fraction", falls, state["env_steps"])
                tb.add_scalar("train/yaw_rate_abs_mean_rad_s", yaw_rate, state["env_steps"])
                for name, value in episode_sums.items():
                    tb.add_scalar(f"episode_sums/{name}", value, state["env_steps"])
                for c, (s_, l_) in enumerate(zip(success, levels)):
                    tb.add_scalar(f"success/{c}_{columns[c]}", s_, state["env_steps"])
                    tb.add_scalar(f"level/{c}_{columns[c]}", l_, state["env_steps"])
            if not quiet:
                done = state["iteration"] / max(stop_at, 1)
                bar = "#" * int(30 * done) + "-" * (30 - int(30 * done))
                cols = " ".join(f"{columns[c][:6]}:{100 * s_:4.0f}%/L{l_:4.1f}"
                                for c, (s_, l_) in enumerate(zip(success, levels)))
                eta = (stop_at - state["iteration"]) * (collect_s + learn_s)
                print(f"[{bar}] it {state['iteration']}/{stop_at} steps {state['env_steps']:.3g} "
                      f"rew {row[3]:+.3f} pos#1 {pos_sum:.2f} fall {falls:.2f} len {length_s:.1f}s "
                      f"std {std:.2f} spin {yaw_rate:.1f}rad/s "
                      f"#2 {'on' if env.pos_bias_switch.active else 'off'} "
                      f"{collect_s:.1f}+{learn_s:.1f}s eta {eta / 60:.0f}m | {cols}"
                      + (" | stairs falls " + " ".join(
                          f"{CAUSE_LABELS[n]} {100 * v:.0f}%" for n, v in stairs_causes.items()
                          if n in CAUSE_LABELS) if stairs_causes else ""), flush=True)
            if time.monotonic() - last_save > config.run.save_interval_s:
                save_checkpoint(checkpoint_path, alg, env, state, config)
                last_save = time.monotonic()
            every = config.run.snapshot_every_iterations
            if every and state["iteration"] % every == 0:
                save_checkpoint(snapshot_path(run_dir, state["iteration"]), alg, env, state, config)
        save_checkpoint(checkpoint_path, alg, env, state, config)
        result = {"iteration": state["iteration"], "env_steps": state["env_steps"],
                  "wall_time_s": state["wall_time_s"], "checkpoint": str(checkpoint_path),
                  "success_rates": {f"{i}_{c}": s_ for i, (c, s_) in enumerate(zip(columns, stats.success_rates()))},
                  "counters": dict(env.counters), "interrupted": stop["flag"]}
        (run_dir / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    finally:
        csv_file.close()
        if tb is not None:
            tb.close()
        for s, h in zip((signal.SIGINT, signal.SIGTERM), old_handlers):
            signal.signal(s, h)
    return result


def config_from_args(args) -> TrainConfig:
    overlays = list(args.overlay or [])
    from ascento_train.config import default_config_path
    for name in args.ablation or []:
        overlays.append(default_config_path().parent / f"ablation_{name}.yaml")
    overrides: dict = {}
    if getattr(args, "num_envs", None):
        overrides.setdefault("ppo", {})["num_envs"] = args.num_envs
    if getattr(args, "seed", None) is not None:
        overrides.setdefault("run", {})["seed"] = args.seed
    if getattr(args, "iterations", None):
        overrides.setdefault("run", {})["max_iterations"] = args.iterations
    return load_train_config(args.config, overlays, overrides)


def run(args) -> int:
    try:
        config = config_from_args(args)
    except (ConfigError, ValueError) as error:
        print(f"ascento train: configuration error: {error}", file=sys.stderr)
        return 2
    if args.check_config:
        print(json.dumps(config.to_dict()))
        return 0
    if args.fresh_critic and not args.resume:
        print("ascento train: --fresh-critic needs --resume", file=sys.stderr)
        return 2
    run_dir = Path(args.run_dir or Path("runs") / config.name)
    resume = None
    if args.resume:
        resume = run_dir / CHECKPOINT_NAME if args.resume == "auto" else Path(args.resume)
        if not resume.exists():
            if args.resume == "auto":
                resume = None
            else:
                print(f"ascento train: --resume {resume}: no such file", file=sys.stderr)
                return 2
    try:
        result = train(config, run_dir, resume, quiet=args.quiet, fresh_critic=args.fresh_critic)
    except ConfigError as error:
        print(f"ascento train: {error}", file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0


def add_common_config_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=None,
                        help="training YAML (default: ascento_train/config/train.yaml)")
    parser.add_argument("--overlay", type=Path, action="append",
                        help="YAML deep-merged over the config (repeatable)")
    parser.add_argument("--ablation", action="append", choices=["no_bool", "no_privileged"],
                        help="ablation overlay (paper: 'no bool', 'no privileged info')")
    parser.add_argument("--num-envs", type=int, default=None, help="override ppo.num_envs")
    parser.add_argument("--seed", type=int, default=None, help="override run.seed")


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "train", help="train the stair-climbing actor (PPO, rsl_rl, MuJoCo on CPU)",
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_config_args(parser)
    parser.add_argument("--iterations", type=int, default=None, help="override run.max_iterations "
                        "(total, counted from iteration 0 also when resuming)")
    parser.add_argument("--run-dir", type=Path, default=None, help="default runs/<name>")
    parser.add_argument("--resume", default=None,
                        help="checkpoint to resume from, or 'auto' (run dir's, if any)")
    parser.add_argument("--fresh-critic", action="store_true",
                        help="with --resume: keep the actor, curriculum and counts, start a new "
                        "critic and optimizer (a fork into --ablation no_privileged)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.add_argument("--check-config", action="store_true",
                        help="validate the configuration, print it as JSON and exit")
    parser.set_defaults(func=run)


def main_config_check(argv: list[str]) -> int:
    """``ascento train --check-config ARGV`` in-process: 0 if the configuration is valid."""
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    args = parser.parse_args(["train", "--check-config", *argv])
    return args.func(args)
