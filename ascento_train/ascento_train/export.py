"""Export an actor: TorchScript (``actor.pt``) and ONNX (``actor.onnx``) of observation normalizer
+ actor mean, and ``metadata.json`` (the policy contract, ``ascento_core.contract``) with the
training record. ``ascento export --checkpoint runs/NAME/checkpoint.pt --out models/actors/NAME``.

Export refuses a checkpoint whose observation layout differs from the contract's.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict

from ascento_core.contract import ContractError, PolicyContract, load_contract
from ascento_core.observation import ACTOR_TERMS

ACTOR_TS = "actor.pt"
ACTOR_ONNX = "actor.onnx"
METADATA = "metadata.json"


class ExportError(ValueError):
    pass


def build_actor_model(obs_size: int, action_size: int, hidden_dims, activation: str = "elu",
                      init_std: float = 0.5):
    """An rsl_rl MLPModel actor (normalizer + MLP + Gaussian head) of the given shape."""
    from rsl_rl.models import MLPModel

    obs = TensorDict({"policy": torch.zeros(1, obs_size)}, batch_size=[1])
    return MLPModel(obs, {"actor": ["policy"]}, "actor", action_size, hidden_dims=list(hidden_dims),
                    activation=activation, obs_normalization=True,
                    distribution_cfg={"class_name": "rsl_rl.modules:GaussianDistribution",
                                      "init_std": init_std, "std_type": "scalar"})


def actor_mean(actor, observation: torch.Tensor) -> torch.Tensor:
    """The torch actor's deterministic output (the reference of the fidelity test)."""
    actor.eval()
    with torch.no_grad():
        td = TensorDict({"policy": observation}, batch_size=[observation.shape[0]])
        return actor(td)


def export_actor(actor, contract: PolicyContract, out_dir: Path) -> dict:
    """Write actor.pt, actor.onnx and metadata.json into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    obs_size = contract.observation_size
    if actor.obs_dim != obs_size:
        raise ExportError(f"actor input size {actor.obs_dim} differs from the contract's "
                          f"observation_size {obs_size}")
    actor.eval()
    jit_module = actor.as_jit().to("cpu").eval()
    scripted = torch.jit.script(jit_module)
    scripted.save(str(out_dir / ACTOR_TS))
    onnx_module = actor.as_onnx(verbose=False).to("cpu").eval()
    torch.onnx.export(onnx_module, (torch.zeros(1, obs_size),), str(out_dir / ACTOR_ONNX),
                      export_params=True, opset_version=18, input_names=["obs"],
                      output_names=["actions"], dynamic_axes={"obs": {0: "batch"},
                                                              "actions": {0: "batch"}},
                      dynamo=False)
    with torch.no_grad():
        probe = scripted(torch.zeros(1, obs_size))
    if probe.shape[-1] != contract.action_size:
        raise ExportError(f"actor output size {probe.shape[-1]} differs from the contract's "
                          f"action_size {contract.action_size}")
    contract.save(out_dir / METADATA)
    return {"torchscript": str(out_dir / ACTOR_TS), "onnx": str(out_dir / ACTOR_ONNX),
            "metadata": str(out_dir / METADATA)}


def export_random_actor(out_dir: Path, seed: int = 0, hidden_dims=(32, 32)) -> PolicyContract:
    """Any small network with valid metadata (for tests of the policy node and eval)."""
    from ascento_train.config import load_train_config
    from ascento_train.env import actor_contract

    torch.manual_seed(seed)
    config = load_train_config()
    contract = actor_contract(config)
    actor = build_actor_model(contract.observation_size, contract.action_size, hidden_dims)
    with torch.no_grad():
        for p in actor.mlp.parameters():
            p.mul_(0.1)
    contract.training = {"note": "random weights (test helper), not trained", "seed": seed}
    export_actor(actor, contract, out_dir)
    return contract


def check_checkpoint_layout(checkpoint: dict, contract: PolicyContract) -> None:
    expected = [t.as_dict() for t in contract.observation_terms]
    got = checkpoint.get("observation_terms")
    if got != expected:
        raise ExportError("checkpoint observation layout differs from the contract: "
                          f"checkpoint {_names(got)} vs metadata {_names(expected)}")


def _names(terms) -> list:
    if not isinstance(terms, list):
        return [repr(terms)]
    return [f"{t.get('name')}[{t.get('size')}]x{t.get('scale')}" for t in terms]


def stair_mode_note(config: dict) -> str:
    """How the training set the stair-mode boolean, in words, for the metadata."""
    if config.get("ablation", {}).get("no_bool"):
        return "stair_mode was always 0 in training (ablation no_bool)"
    fraction = float(config.get("task", {}).get("stair_mode_on_other_terrains_fraction", 0.0))
    if fraction > 0.0:
        return (f"stair_mode = 1 on the stairs columns and in {100 * fraction:g} % of the "
                f"episodes elsewhere, 0 otherwise")
    return "stair_mode = 1 on the stairs columns, 0 elsewhere"


def _actor_from_checkpoint(checkpoint: dict, source: str = ""):
    """(torch actor, contract) of a checkpoint, its observation layout checked."""
    from ascento_core.config import load_config
    from ascento_train.config import TrainConfig
    from ascento_train.env import actor_contract

    config = load_config(TrainConfig, checkpoint["config"], source=source)
    contract = actor_contract(config)
    check_checkpoint_layout(checkpoint, contract)
    actor = build_actor_model(contract.observation_size, contract.action_size,
                              config.ppo.actor_hidden_dims, config.ppo.activation)
    actor.load_state_dict(checkpoint["actor_state_dict"], strict=True)
    return actor, contract


def actor_module_from_checkpoint(checkpoint: dict):
    """The checkpoint's deterministic actor as a callable on (N, 27) observation tensors."""
    actor, _ = _actor_from_checkpoint(checkpoint)
    return lambda observation: actor_mean(actor, observation)


def export_checkpoint(checkpoint_path: Path, out_dir: Path, evaluation: dict | None = None) -> dict:
    checkpoint = torch.load(checkpoint_path, map_location="cpu", weights_only=False)
    actor, contract = _actor_from_checkpoint(checkpoint, source=str(checkpoint_path))
    contract.training = {
        "config": checkpoint["config"], "git_commit": checkpoint.get("git_commit", "unknown"),
        "iterations": int(checkpoint["iter"]), "env_steps": int(checkpoint["env_steps"]),
        "wall_time_s": float(checkpoint["wall_time_s"]),
        "checkpoint_sha256": hashlib.sha256(Path(checkpoint_path).read_bytes()).hexdigest(),
        "counters": checkpoint.get("counters", {}),
        "ablation": checkpoint["config"].get("ablation", {}),
        "stair_mode_note": stair_mode_note(checkpoint["config"]),
    }
    if "averaged_from" in checkpoint:  # written by ``ascento average``
        contract.training["averaged_from"] = checkpoint["averaged_from"]
    if "distilled_from" in checkpoint:  # written by ``ascento distill``
        contract.training["distilled_from"] = checkpoint["distilled_from"]
    contract.evaluation = evaluation or {}
    return export_actor(actor, contract, out_dir)


def load_exported(policy_dir: Path):
    """(TorchScript module, contract) of an exported actor; the contract must match the code's
    observation terms (name, size, scale) or loading fails."""
    policy_dir = Path(policy_dir)
    contract = load_contract(policy_dir / METADATA)
    code = [(t.name, t.size, t.scale) for t in ACTOR_TERMS]
    meta = [(t.name, t.size, t.scale) for t in contract.observation_terms]
    if code != meta:
        raise ContractError(f"{policy_dir / METADATA}: observation terms {meta} differ from "
                            f"this code's {code}")
    module = torch.jit.load(str(policy_dir / ACTOR_TS), map_location="cpu").eval()
    return module, contract


# Record keys of the protocol's variants and probes (``ascento eval``'s ``key``), kept when
# the protocol itself is recorded again; "disturbed" also names its subsets ("disturbed_delay").
EXTRA_EVALUATIONS = ("hold_first", "turn_in_place", "spawn_yaw", "thigh_contact_continues",
                     "disturbed")


def update_evaluation(policy_dir: Path, evaluation: dict, key: str | None = None) -> None:
    """Store the paper protocol's results as the metadata's evaluation record (``key`` None),
    or another protocol's under ``key`` inside it; each keeps the other's."""
    contract = load_contract(Path(policy_dir) / METADATA)
    record = dict(contract.evaluation) if isinstance(contract.evaluation, dict) else {}
    if key is None:
        kept = {k: v for k, v in record.items()
                if k in EXTRA_EVALUATIONS or k.startswith("disturbed_")}
        contract.evaluation = {**evaluation, **kept}
    else:
        record[key] = evaluation
        contract.evaluation = record
    contract.save(Path(policy_dir) / METADATA)


def run(args) -> int:
    try:
        paths = export_checkpoint(args.checkpoint, args.out)
    except (ExportError, ContractError, KeyError, FileNotFoundError) as error:
        print(f"ascento export: {error}", file=sys.stderr)
        return 2
    print(json.dumps(paths))
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("export", help="export a checkpoint to TorchScript + ONNX + "
                                   "metadata.json", description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True, help="e.g. models/actors/NAME")
    parser.set_defaults(func=run)


def random_observations(n: int, size: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, 1.0, size=(n, size)).astype(np.float32)
