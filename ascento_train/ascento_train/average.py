"""``ascento average``: one checkpoint whose networks are the element-wise mean of a run's
snapshots (weight averaging, as in stochastic weight averaging).

Why: on the stairs PPO swings between snapshots a few hundred iterations apart (scratch line,
``runs/a13``: 63.3 % at 14 cm at iteration 12000, 13.0 % at 12200, 300 trials each), so picking
one snapshot is picking one sample of that noise. Snapshots of one run at a small learning rate
sit in one basin of the loss; their mean is a policy near the basin's centre rather than at one
of its noisy edges. Whether it is better is for ``ascento eval`` to say, not this module.

What is averaged: every floating-point tensor of the actor and the critic (weights, biases, the
action std). The observation normalizers are averaged through their mean and variance, and their
std is recomputed from the averaged variance (rsl_rl's ``EmpiricalNormalization`` keeps
``_std = sqrt(_var)``); their sample count is the newest snapshot's. Everything else (iteration,
env steps, wall time, curriculum, optimizer state, config) is the newest snapshot's, so a run
resumed from an average continues from the newest one's bookkeeping. The result records its
sources under ``averaged_from`` (iteration and SHA-256 of each), and ``ascento export`` copies
that record into the actor's metadata.

Snapshots that do not share one observation contract, critic size or network shapes are refused
(an average across layouts is meaningless), as are an empty list and a repeated iteration.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

NETWORKS = ("actor_state_dict", "critic_state_dict")
# rsl_rl's EmpiricalNormalization buffers, prefixed by the model's attribute name.
NORMALIZER_VAR, NORMALIZER_STD = "_var", "_std"


class AverageError(ValueError):
    pass


def _check_compatible(reference: dict, reference_path: Path, other: dict, other_path: Path) -> None:
    for key in ("observation_terms", "contract_fingerprint", "critic_size"):
        if other.get(key) != reference.get(key):
            raise AverageError(f"{other_path}: {key} differs from {reference_path}'s; "
                               "snapshots of different observation contracts cannot be averaged")
    for network in NETWORKS:
        ours, theirs = reference[network], other[network]
        if set(ours) != set(theirs):
            raise AverageError(f"{other_path}: {network} has keys "
                               f"{sorted(set(ours) ^ set(theirs))} that {reference_path} lacks "
                               "or has")
        for name, tensor in ours.items():
            if tuple(theirs[name].shape) != tuple(tensor.shape):
                raise AverageError(f"{other_path}: {network}.{name} has shape "
                                   f"{tuple(theirs[name].shape)}, {reference_path} has "
                                   f"{tuple(tensor.shape)}")


def average_state_dicts(state_dicts: list[dict]) -> dict:
    """The element-wise mean of floating-point tensors; normalizer std from the mean variance;
    integer tensors (sample counts) from the last state dict."""
    newest = state_dicts[-1]
    out = {}
    for name, tensor in newest.items():
        if not torch.is_floating_point(tensor):
            out[name] = tensor.clone()
            continue
        out[name] = torch.stack([sd[name].to(torch.float64) for sd in state_dicts]).mean(0) \
            .to(tensor.dtype)
    for name in newest:
        if name.endswith("." + NORMALIZER_STD) or name == NORMALIZER_STD:
            var_name = name[: -len(NORMALIZER_STD)] + NORMALIZER_VAR
            if var_name in out:
                out[name] = out[var_name].sqrt()
    return out


def average_checkpoints(paths: list[Path]) -> dict:
    """A checkpoint body (as ``torch.save`` writes it) averaging ``paths``' networks; the newest
    (highest iteration) checkpoint gives everything else."""
    from ascento_train.train import checkpoint_file_record, load_checkpoint

    if not paths:
        raise AverageError("no checkpoints to average")
    loaded = [(Path(p), load_checkpoint(p)) for p in paths]
    loaded.sort(key=lambda item: int(item[1]["iter"]))
    reference_path, reference = loaded[-1]
    for path, body in loaded[:-1]:
        _check_compatible(reference, reference_path, body, path)
    iterations = [int(body["iter"]) for _, body in loaded]
    if len(set(iterations)) != len(iterations):
        raise AverageError(f"checkpoints {[str(p) for p, _ in loaded]} repeat an iteration "
                           f"({iterations}); each snapshot counts once")
    result = dict(reference)
    for network in NETWORKS:
        result[network] = average_state_dicts([body[network] for _, body in loaded])
    result["averaged_from"] = [checkpoint_file_record(path, body) for path, body in loaded]
    return result


def write_average(paths: list[Path], out: Path) -> dict:
    body = average_checkpoints(paths)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    torch.save(body, tmp)
    tmp.replace(out)
    return body


def run(args) -> int:
    try:
        body = write_average(args.checkpoints, args.out)
    except (AverageError, FileNotFoundError) as error:
        print(f"ascento average: {error}", file=sys.stderr)
        return 2
    sources = ", ".join(str(s["iteration"]) for s in body["averaged_from"])
    print(f"wrote {args.out}: mean of iterations {sources} (bookkeeping of {body['iter']})")
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("average", help="average snapshots' weights into one "
                                   "checkpoint", description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoints", type=Path, nargs="+", help="checkpoints (.pt) to average")
    parser.add_argument("--out", type=Path, required=True, help="checkpoint to write")
    parser.set_defaults(func=run)
