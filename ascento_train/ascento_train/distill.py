"""``ascento distill``: one actor that acts like one teacher with stair mode on and like another
with it off (policy distillation, DAgger-style, on the training task).

Why: PPO fine-tunes of the line trade one stair mode for the other. ``ascento_stairs_v19`` climbs
best with stair mode on but drives the other terrains with it off in 93.5 % (2000 trials), where
its parent ``ascento_stairs_v18`` drives them in 96.8 %. Both read the same observation contract,
so one network can carry both behaviours: the stair-mode input tells them apart.

How (DAgger, Ross et al. 2011): the student (initialised from ``--student``, by default the
stair-mode-on teacher) drives the training environment (curriculum, randomization, noise and
delays as in training, stair mode drawn per episode as the config says); every observation is
labelled with the deterministic action of the teacher of the stair mode *in that observation*
(the bit the actor sees, so that the labels are a function of the input); the student's mean
action is fitted to the labels by mean-squared error over the samples of the last
``buffer_iterations`` iterations. Only the actor's MLP is trained: its observation normalizer
and action std stay the student's, the critic and the optimizer state are carried over
unchanged (a PPO run can resume from the result).

Per iteration it logs the on-policy error of the fresh batch, before the update, per stair mode
(``mse_on`` / ``mse_off``, mean over the 6 actions, in action units) and the success of the
finished episodes per terrain column and per stair mode on the other terrains.

Output: ``checkpoint.pt`` (and ``snapshots/``) in the training checkpoint format, so that
``ascento select`` and ``ascento export`` take it. ``iter`` counts on from the student's (one per
distillation iteration), ``env_steps`` and ``wall_time_s`` add the distillation's, and
``distilled_from`` records both teachers and the student (path, SHA-256, iteration; a student
that was itself distilled keeps its own record inside), which ``ascento export`` copies into the
metadata.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict

from ascento_core.config import (ConfigError, deep_merge, field, load_config, non_negative,
                                 positive)
from ascento_core.observation import term_slices
from ascento_core.paths import config_file

STAIR_MODE_INDEX = term_slices()["stair_mode"].start


@dataclass
class DistillConfig:
    num_envs: int = field(512, "parallel environments driven by the student", positive)
    num_steps_per_env: int = field(48, "control steps per env per iteration", positive)
    learning_rate: float = field(1e-4, "Adam learning rate of the student's MLP", positive)
    minibatch_size: int = field(4096, "samples per gradient step", positive)
    updates_per_iteration: int = field(20, "gradient steps per iteration", positive)
    buffer_iterations: int = field(
        20, "DAgger's aggregated data set: the samples of the last N iterations (older states "
        "were visited by an older student)", positive)
    exploration_std: float = field(
        0.05, "Gaussian noise added to the student's mean action while driving (action units), "
        "so that the data covers the states next to its path", non_negative)
    max_grad_norm: float = field(1.0, "gradient clip", positive)
    snapshot_every_iterations: int = field(
        25, "also keep every N-th iteration as snapshots/checkpoint_<iter>.pt (0 = none)",
        non_negative)
    save_interval_s: float = field(180.0, "checkpoint at most this often (and at the end)",
                                   positive)

    def to_dict(self) -> dict:
        return asdict(self)


def default_distill_config_path() -> Path:
    return config_file("ascento_train", "distill.yaml")


def load_distill_config(path: Path | None = None, overrides: dict | None = None) -> DistillConfig:
    from ascento_train.config import _read_yaml

    path = Path(path) if path else default_distill_config_path()
    data = _read_yaml(path)
    if overrides:
        data = deep_merge(data, overrides)
    return load_config(DistillConfig, data, source=str(path))


def env_config_from_checkpoint(checkpoint: dict, overlays=(), overrides: dict | None = None,
                               source: str = ""):
    """The student's own training config, then ``overlays`` and ``overrides`` (validated)."""
    from ascento_train.config import train_config_from_data

    return train_config_from_data(checkpoint["config"], overlays, overrides, source=source)


@dataclass
class Teacher:
    file: dict  # path, SHA-256, iteration (``checkpoint_file_record``)
    fingerprint: str
    act: Callable[[torch.Tensor], torch.Tensor]

    def record(self) -> dict:
        return {**self.file, "contract_fingerprint": self.fingerprint}


def load_teacher(path: Path) -> Teacher:
    from ascento_train.export import actor_module_from_checkpoint
    from ascento_train.train import checkpoint_file_record, load_checkpoint

    checkpoint = load_checkpoint(path)
    return Teacher(file=checkpoint_file_record(path, checkpoint),
                   fingerprint=str(checkpoint.get("contract_fingerprint")),
                   act=actor_module_from_checkpoint(checkpoint))


def check_same_contract(student: dict, student_path: Path, teachers: dict[str, Teacher]) -> None:
    """Teachers and student must read one observation contract (else a label is the answer to
    another question)."""
    want = str(student.get("contract_fingerprint"))
    for mode, teacher in teachers.items():
        if teacher.fingerprint != want:
            raise ConfigError(f"--teacher-{mode} {teacher.file['path']}: contract fingerprint "
                              f"{teacher.fingerprint} differs from the student's ({student_path}: "
                              f"{want}); a teacher of another observation contract cannot label "
                              f"this student's observations")


def teacher_actions(observations: torch.Tensor, on: Callable, off: Callable) -> torch.Tensor:
    """(N, 6) labels: ``on``'s action where the observation's stair mode is on, ``off``'s where
    it is off."""
    stair_on = observations[:, STAIR_MODE_INDEX] > 0.5
    labels = None
    for mask, teacher in ((stair_on, on), (~stair_on, off)):
        if not bool(mask.any()):
            continue
        with torch.no_grad():
            actions = teacher(observations[mask])
        if labels is None:
            labels = torch.zeros(observations.shape[0], actions.shape[1], dtype=actions.dtype)
        labels[mask] = actions
    return labels


class SampleBuffer:
    """The last ``capacity`` (observation, label) samples, a ring."""

    def __init__(self, capacity: int, obs_size: int, action_size: int):
        self.capacity = int(capacity)
        self.obs = torch.zeros(self.capacity, obs_size)
        self.labels = torch.zeros(self.capacity, action_size)
        self.size = 0
        self._next = 0

    def add(self, obs: torch.Tensor, labels: torch.Tensor) -> None:
        n = obs.shape[0]
        if n > self.capacity:
            raise ValueError(f"a batch of {n} samples exceeds the buffer's {self.capacity}")
        idx = (self._next + torch.arange(n)) % self.capacity
        self.obs[idx] = obs
        self.labels[idx] = labels
        self._next = int((self._next + n) % self.capacity)
        self.size = min(self.capacity, self.size + n)

    def sample(self, n: int, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        idx = torch.randint(0, self.size, (n,), generator=generator)
        return self.obs[idx], self.labels[idx]


def student_mean(actor, observations: torch.Tensor) -> torch.Tensor:
    """The actor's deterministic output, differentiable."""
    return actor(TensorDict({"policy": observations}, batch_size=[observations.shape[0]]))


def fit(actor, optimizer, buffer: SampleBuffer, updates: int, minibatch_size: int,
        generator: torch.Generator, max_grad_norm: float) -> float:
    """``updates`` Adam steps of the MSE between the student's mean and the labels; the mean
    loss over them."""
    params = [p for group in optimizer.param_groups for p in group["params"]]
    total = 0.0
    for _ in range(updates):
        obs, labels = buffer.sample(min(minibatch_size, buffer.size), generator)
        loss = torch.mean((student_mean(actor, obs) - labels) ** 2)
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, max_grad_norm)
        optimizer.step()
        total += float(loss.detach())
    return total / updates


def mode_errors(prediction: torch.Tensor, labels: torch.Tensor, observations: torch.Tensor) -> dict:
    """Mean squared error per stair mode (NaN where a mode has no samples), and the off share."""
    on = observations[:, STAIR_MODE_INDEX] > 0.5
    err = ((prediction - labels) ** 2).mean(dim=1)
    return {"mse_on": float(err[on].mean()) if on.any() else float("nan"),
            "mse_off": float(err[~on].mean()) if (~on).any() else float("nan"),
            "off_share": float((~on).float().mean())}


def distill(env_config, dcfg: DistillConfig, student_path: Path, teacher_on_path: Path,
            teacher_off_path: Path, run_dir: Path, iterations: int, quiet: bool = False) -> dict:
    """Runs ``iterations`` distillation iterations; returns the summary (also summary.json)."""
    from ascento_train.env import AscentoStairEnv
    from ascento_train.export import _actor_from_checkpoint
    from ascento_train.train import (CHECKPOINT_NAME, RunStats, checkpoint_file_record,
                                     git_commit, load_checkpoint, snapshot_path)

    torch.set_num_threads(env_config.run.torch_threads)
    torch.manual_seed(env_config.run.seed)
    generator = torch.Generator().manual_seed(env_config.run.seed)
    noise = torch.Generator().manual_seed(env_config.run.seed + 1)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    student_ckpt = load_checkpoint(student_path)
    teachers = {"on": load_teacher(teacher_on_path), "off": load_teacher(teacher_off_path)}
    check_same_contract(student_ckpt, student_path, teachers)
    # Refuses a student of another observation layout (check_checkpoint_layout).
    actor, _ = _actor_from_checkpoint(student_ckpt, source=str(student_path))
    std_before = actor.distribution.std_param.detach().clone()
    optimizer = torch.optim.Adam(actor.mlp.parameters(), lr=dcfg.learning_rate)

    (run_dir / "config.json").write_text(json.dumps(
        {"env": env_config.to_dict(), "distill": dcfg.to_dict(), "student": str(student_path),
         "teacher_on": str(teacher_on_path), "teacher_off": str(teacher_off_path)}, indent=2) + "\n")
    # The critic is not trained here: no terrain scan.
    env = AscentoStairEnv(env_config, num_envs=dcfg.num_envs, compute_critic=False)
    env.curriculum.load_state_dict(student_ckpt["curriculum"])
    env.reset()
    env.randomize_episode_progress()
    obs_size, action_size = actor.obs_dim, env.num_actions
    buffer = SampleBuffer(dcfg.buffer_iterations * dcfg.num_envs * dcfg.num_steps_per_env,
                          obs_size, action_size)
    commit = git_commit()
    if student_ckpt.get("git_commit") and student_ckpt["git_commit"] != commit:
        commit = f"{student_ckpt['git_commit']} then {commit}"
    start_iteration = int(student_ckpt["iter"])
    state = {"iteration": start_iteration, "env_steps": int(student_ckpt["env_steps"]),
             "wall_time_s": float(student_ckpt["wall_time_s"])}
    provenance = {"student": checkpoint_file_record(student_path, student_ckpt),
                  "teacher_on": teachers["on"].record(), "teacher_off": teachers["off"].record(),
                  "distill_config": dcfg.to_dict(), "iterations": 0, "env_steps": 0}
    if "distilled_from" in student_ckpt:  # a student distilled before: keep the chain
        provenance["student"]["distilled_from"] = student_ckpt["distilled_from"]

    columns = env_config.terrain.columns
    stairs_columns = {i for i, c in enumerate(columns) if c in env_config.terrain.stairs_kinds}
    stats = RunStats(env.tiles.num_columns)
    other_by_mode = {0: [], 1: []}  # success of full episodes on the other terrains
    header = ["iteration", "env_steps", "wall_time_s", "mse_on", "mse_off", "off_share",
              "fit_loss", "other_success_on", "other_success_off", "collect_s", "learn_s",
              *[f"success_{i}_{c}" for i, c in enumerate(columns)],
              *[f"level_{i}_{c}" for i, c in enumerate(columns)]]
    csv_path = run_dir / "progress.csv"
    new_csv = not csv_path.exists()
    csv_file = open(csv_path, "a", newline="")
    writer = csv.writer(csv_file)
    if new_csv:
        writer.writerow(header)

    def save(path: Path) -> None:
        body = dict(student_ckpt)
        body.update({"actor_state_dict": actor.state_dict(), "iter": state["iteration"],
                     "env_steps": state["env_steps"], "wall_time_s": state["wall_time_s"],
                     "curriculum": env.curriculum.state_dict(), "config": env_config.to_dict(),
                     "counters": dict(env.counters), "git_commit": commit,
                     "distilled_from": dict(provenance)})
        tmp = path.with_suffix(".tmp")
        torch.save(body, tmp)
        os.replace(tmp, path)

    stop = {"flag": False}

    def on_signal(signum, frame):
        stop["flag"] = True
        print(f"[distill] signal {signum}: checkpointing and stopping", flush=True)

    old_handlers = [signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)]
    obs = env.get_observations()["policy"]
    last_save = time.monotonic()
    checkpoint_path = run_dir / CHECKPOINT_NAME
    batch_obs = torch.zeros(dcfg.num_steps_per_env, dcfg.num_envs, obs_size)
    try:
        for _ in range(iterations):
            if stop["flag"]:
                break
            t0 = time.monotonic()
            actor.eval()
            for step in range(dcfg.num_steps_per_env):
                batch_obs[step] = obs
                with torch.no_grad():
                    mean = student_mean(actor, obs)
                action = mean + dcfg.exploration_std * torch.randn(mean.shape, generator=noise)
                mode_before = env.stair_mode.copy()
                out, _, _, extras = env.step(action)
                obs = out["policy"]
                if "episodes" in extras:
                    episodes = extras["episodes"]
                    stats.add(episodes)
                    full = episodes["full"]
                    for env_id, column, ok in zip(episodes["env_ids"][full],
                                                  episodes["column"][full],
                                                  episodes["success"][full]):
                        if int(column) not in stairs_columns:
                            lst = other_by_mode[int(mode_before[env_id] > 0.5)]
                            lst.append(float(ok))
                            del lst[:-400]
            collect_s = time.monotonic() - t0
            t1 = time.monotonic()
            torch.set_num_threads(env_config.run.learn_torch_threads)
            try:
                flat = batch_obs.reshape(-1, obs_size).clone()
                labels = teacher_actions(flat, teachers["on"].act, teachers["off"].act)
                with torch.no_grad():
                    errors = mode_errors(student_mean(actor, flat), labels, flat)
                buffer.add(flat, labels)
                actor.train()
                fit_loss = fit(actor, optimizer, buffer, dcfg.updates_per_iteration,
                               dcfg.minibatch_size, generator, dcfg.max_grad_norm)
            finally:
                torch.set_num_threads(env_config.run.torch_threads)
            learn_s = time.monotonic() - t1
            state["iteration"] += 1
            samples = dcfg.num_envs * dcfg.num_steps_per_env
            state["env_steps"] += samples
            state["wall_time_s"] += time.monotonic() - t0
            provenance["iterations"] += 1
            provenance["env_steps"] += samples
            success = stats.success_rates()
            levels = env.curriculum.mean_level(env.tiles.num_columns).tolist()
            other = [float(np.mean(other_by_mode[m])) if other_by_mode[m] else float("nan")
                     for m in (1, 0)]
            writer.writerow([state["iteration"], state["env_steps"], round(state["wall_time_s"], 2),
                             errors["mse_on"], errors["mse_off"], errors["off_share"], fit_loss,
                             *other, round(collect_s, 3), round(learn_s, 3), *success, *levels])
            csv_file.flush()
            if not quiet:
                cols = " ".join(f"{columns[c][:6]}:{100 * s_:4.0f}%/L{l_:4.1f}"
                                for c, (s_, l_) in enumerate(zip(success, levels)))
                print(f"[distill] it {state['iteration']} ({provenance['iterations']}/{iterations}) "
                      f"mse on {errors['mse_on']:.2e} off {errors['mse_off']:.2e} "
                      f"(off {100 * errors['off_share']:.0f}% of samples) fit {fit_loss:.2e} | "
                      f"other terrains on {100 * other[0]:.0f}% off {100 * other[1]:.0f}% | "
                      f"{collect_s:.1f}+{learn_s:.1f}s | {cols}", flush=True)
            if time.monotonic() - last_save > dcfg.save_interval_s:
                save(checkpoint_path)
                last_save = time.monotonic()
            every = dcfg.snapshot_every_iterations
            if every and provenance["iterations"] % every == 0:
                save(snapshot_path(run_dir, state["iteration"]))
        if not torch.equal(actor.distribution.std_param.detach(), std_before):
            raise RuntimeError("the student's action std changed: only its MLP is trained")
        save(checkpoint_path)
        result = {"iteration": state["iteration"], "distill_iterations": provenance["iterations"],
                  "env_steps": state["env_steps"], "wall_time_s": state["wall_time_s"],
                  "checkpoint": str(checkpoint_path), "interrupted": stop["flag"],
                  "last_mse_on": errors["mse_on"] if provenance["iterations"] else None,
                  "last_mse_off": errors["mse_off"] if provenance["iterations"] else None}
        (run_dir / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    finally:
        csv_file.close()
        for s, h in zip((signal.SIGINT, signal.SIGTERM), old_handlers):
            signal.signal(s, h)
    return result


def run(args) -> int:
    from ascento_train.train import load_checkpoint

    student = args.student or args.teacher_on
    if args.iterations <= 0:
        print(f"ascento distill: --iterations must be > 0, got {args.iterations}", file=sys.stderr)
        return 2
    for flag, path in (("--student", student), ("--teacher-on", args.teacher_on),
                       ("--teacher-off", args.teacher_off)):
        if not Path(path).is_file():
            print(f"ascento distill: {flag} {path}: no such file", file=sys.stderr)
            return 2
    overrides: dict = {}
    if args.seed is not None:
        overrides["run"] = {"seed": args.seed}
    try:
        dcfg = load_distill_config(args.config, {"num_envs": args.num_envs} if args.num_envs else None)
        env_config = env_config_from_checkpoint(load_checkpoint(Path(student)), args.overlay or [],
                                                overrides, source=str(student))
        result = distill(env_config, dcfg, Path(student), Path(args.teacher_on),
                         Path(args.teacher_off), Path(args.run_dir), args.iterations,
                         quiet=args.quiet)
    except (ConfigError, ValueError) as error:
        print(f"ascento distill: {error}", file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "distill", help="distil two teachers (stair mode on / off) into one actor (DAgger)",
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--teacher-on", type=Path, required=True,
                        help="checkpoint whose actor labels the stair-mode-on observations")
    parser.add_argument("--teacher-off", type=Path, required=True,
                        help="checkpoint whose actor labels the stair-mode-off observations")
    parser.add_argument("--student", type=Path, default=None,
                        help="checkpoint the student starts from, and whose training config "
                        "drives the environment (default: --teacher-on)")
    parser.add_argument("--run-dir", type=Path, required=True, help="output folder")
    parser.add_argument("--iterations", type=int, required=True, help="distillation iterations")
    parser.add_argument("--config", type=Path, default=None,
                        help="distillation YAML (default: ascento_train/config/distill.yaml)")
    parser.add_argument("--overlay", type=Path, action="append",
                        help="training YAML deep-merged over the student's config (repeatable)")
    parser.add_argument("--num-envs", type=int, default=None, help="override num_envs")
    parser.add_argument("--seed", type=int, default=None, help="override run.seed")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.set_defaults(func=run)
