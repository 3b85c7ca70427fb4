"""Small actors for the policy tests: a real torch MLP (27 -> 6) saved as TorchScript and ONNX,
with a metadata.json written by ``ascento_core.contract`` for the robot model."""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import torch

from ascento_core.contract import contract_for_robot
from ascento_core.robot import load_robot

ACTION_SCALE_POSITION_RAD = 0.5
ACTION_SCALE_VELOCITY_RAD_S = 10.0
ACTION_CLIP = 5.0
PERIOD_S = 0.02


def robot_contract(**overrides):
    kwargs = dict(action_scale_position_rad=ACTION_SCALE_POSITION_RAD,
                  action_scale_velocity_rad_s=ACTION_SCALE_VELOCITY_RAD_S,
                  action_clip=ACTION_CLIP, control_period_s=PERIOD_S)
    kwargs.update(overrides)
    return contract_for_robot(load_robot(), **kwargs)


def small_mlp(inputs: int = 27, outputs: int = 6, seed: int = 0, gain: float = 0.1):
    torch.manual_seed(seed)
    net = torch.nn.Sequential(torch.nn.Linear(inputs, 32), torch.nn.ELU(),
                              torch.nn.Linear(32, outputs))
    with torch.no_grad():
        for p in net.parameters():
            p.mul_(gain)
    return net.eval()


def save_torchscript(net, path: Path) -> Path:
    torch.jit.script(net).save(str(path))
    return path


def save_onnx(net, path: Path, inputs: int = 27) -> Path:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(net, (torch.zeros(1, inputs),), str(path), input_names=["obs"],
                          output_names=["actions"], dynamo=False)
    return path


def write_actor(folder: Path, kind: str = "torchscript", net=None, contract=None,
                metadata: dict | None = None) -> Path:
    """Actor file + metadata.json in ``folder``; returns the actor path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    net = net if net is not None else small_mlp()
    inputs = net[0].in_features if isinstance(net, torch.nn.Sequential) else 27
    path = save_torchscript(net, folder / "policy.pt") if kind == "torchscript" else \
        save_onnx(net, folder / "policy.onnx", inputs)
    body = metadata if metadata is not None else (contract or robot_contract()).to_dict()
    (folder / "metadata.json").write_text(json.dumps(body, indent=2))
    return path


def reference_action(net, observation: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return net(torch.from_numpy(np.asarray(observation, np.float32)[None])).numpy()[0]
