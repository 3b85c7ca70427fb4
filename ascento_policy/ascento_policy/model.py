"""Load an actor (TorchScript or ONNX) with its contract, and refuse to run on any mismatch.

Every check names exactly what differs, because the usual deployment failure (a shaking robot)
comes from an observation, joint order, scale or gain that differs silently between training and
deployment. ``check_startup`` gathers all problems at once so that one start shows them all.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ascento_core.contract import KNOWN_TERMS, ContractError, PolicyContract, load_contract

TORCHSCRIPT_SUFFIXES = (".pt", ".jit", ".ts", ".torchscript")
ONNX_SUFFIXES = (".onnx",)
GAIN_TOLERANCE = 1e-9


class ModelMismatchError(RuntimeError):
    """The actor, its metadata and the robot do not agree; the message lists every difference."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("refusing to run the policy:\n  - " + "\n  - ".join(self.problems))


class InferenceError(RuntimeError):
    pass


class ActorNetwork:
    """One observation vector in, one action vector out (batch of one, float32)."""

    kind = "?"
    input_size: int | None = None  # None when the file does not say (TorchScript without Linear)
    output_size: int | None = None

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class TorchScriptActor(ActorNetwork):
    kind = "torchscript"

    def __init__(self, path: Path):
        import torch

        # One thread: the 50 Hz loop shares 2 cores with the sim; a pool only adds wake-up jitter.
        torch.set_num_threads(1)
        self._torch = torch
        try:
            with warnings.catch_warnings():
                # torch 2.13 deprecates jit.load in favour of torch.export; rsl_rl still ships .pt.
                warnings.simplefilter("ignore", DeprecationWarning)
                self._module = torch.jit.load(str(path), map_location="cpu")
        except Exception as error:  # torch raises RuntimeError/ValueError variants
            raise ContractError(f"actor {path}: not a loadable TorchScript file: {error}") from None
        self._module.eval()
        weights = [p for name, p in self._module.named_parameters() if p.dim() == 2]
        # A TorchScript file does not declare its input shape; the first and last matrices of an
        # MLP give it (checked again by the probe inference below).
        if weights:
            self.input_size = int(weights[0].shape[1])
            self.output_size = int(weights[-1].shape[0])

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        torch = self._torch
        with torch.inference_mode():
            out = self._module(torch.from_numpy(observation.reshape(1, -1)))
        if isinstance(out, (tuple, list)):
            out = out[0]
        return out.numpy().reshape(-1)


class OnnxActor(ActorNetwork):
    kind = "onnx"

    def __init__(self, path: Path):
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        # No pool thread may spin after a call: the loop shares two cores with the sim.
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        options.add_session_config_entry("session.inter_op.allow_spinning", "0")
        try:
            self._session = ort.InferenceSession(str(path), sess_options=options,
                                                 providers=["CPUExecutionProvider"])
        except Exception as error:
            raise ContractError(f"actor {path}: not a loadable ONNX file: {error}") from None
        inputs, outputs = self._session.get_inputs(), self._session.get_outputs()
        if len(inputs) != 1:
            raise ContractError(f"actor {path}: expected one input (the observation), got "
                                f"{[i.name for i in inputs]} (recurrent exports are not supported)")
        self._input_name = inputs[0].name
        self._output_names = [outputs[0].name]
        last = lambda shape: shape[-1] if shape and isinstance(shape[-1], int) else None  # noqa
        self.input_size, self.output_size = last(inputs[0].shape), last(outputs[0].shape)
        # A bound input buffer: a call copies the observation in and skips run()'s per-call
        # feed validation (the fixed-size float32 vector is checked here, once).
        self._binding = self._input = None
        if self.input_size is not None and inputs[0].type == "tensor(float)":
            self._input = np.zeros((1, self.input_size), dtype=np.float32)
            self._binding = self._session.io_binding()
            self._binding.bind_cpu_input(self._input_name, self._input)
            self._binding.bind_output(self._output_names[0], "cpu")

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        if self._binding is not None and observation.size == self.input_size:
            self._input[0] = observation
            self._session.run_with_iobinding(self._binding)
            return self._binding.copy_outputs_to_cpu()[0].reshape(-1)
        (out,) = self._session.run(self._output_names, {self._input_name: observation.reshape(1, -1)})
        return np.asarray(out).reshape(-1)


def load_network(path: Path) -> ActorNetwork:
    path = Path(path)
    if not path.is_file():
        raise ContractError(f"actor file {path} does not exist")
    suffix = path.suffix.lower()
    if suffix in TORCHSCRIPT_SUFFIXES:
        return TorchScriptActor(path)
    if suffix in ONNX_SUFFIXES:
        return OnnxActor(path)
    raise ContractError(f"actor file {path}: unknown format '{suffix}'; expected TorchScript "
                        f"{TORCHSCRIPT_SUFFIXES} or ONNX {ONNX_SUFFIXES}")


def metadata_path_for(model_path: Path, metadata_path: Path | None = None) -> Path:
    return Path(metadata_path) if metadata_path else Path(model_path).with_name("metadata.json")


def contract_problems(contract: PolicyContract, robot) -> list[str]:
    """Differences between the contract and what this node can build / the motors run."""
    problems = []
    for term in contract.observation_terms:
        if term.name not in KNOWN_TERMS:
            problems.append(f"observation term '{term.name}' is unknown; known: "
                            f"{sorted(KNOWN_TERMS)}")
    sizes = {"base_angular_velocity": 3, "projected_gravity": 3, "goal_direction": 2,
             "heading_error": 1, "height_command": 1, "stair_mode": 1,
             "joint_positions": len(contract.position_joint_names),
             "joint_velocities": len(contract.joint_names), "last_action": contract.action_size}
    for term in contract.observation_terms:
        if term.name in sizes and term.size != sizes[term.name]:
            problems.append(f"observation term '{term.name}' has size {term.size}, but it is "
                            f"{sizes[term.name]} values here")
    names = [t.name for t in contract.observation_terms]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        problems.append(f"observation terms listed more than once: {duplicated}")
    robot_joints = list(robot.joint_names)
    if sorted(contract.joint_names) != sorted(robot_joints):
        problems.append(f"metadata joint_names {contract.joint_names} differ from the robot "
                        f"model's joints {robot_joints}")
    unknown_position = [j for j in contract.position_joint_names if j not in contract.joint_names]
    if unknown_position:
        problems.append(f"position_joint_names {unknown_position} are not in joint_names")
    missing_default = [j for j in contract.position_joint_names
                       if j not in contract.default_joint_positions_rad]
    if missing_default:
        problems.append(f"default_joint_positions_rad lacks {missing_default}")
    for action in contract.actions:
        joint = action["joint"]
        if joint in robot_joints:
            robot_kind = robot.joints[robot.index(joint)].control
            if action["kind"] != robot_kind:
                problems.append(f"action for '{joint}' is a {action['kind']} target but the "
                                f"motor is {robot_kind}-controlled")
    for joint in robot.joints:
        gains = contract.pd_gains.get(joint.name)
        if gains is None:
            problems.append(f"pd_gains lacks joint '{joint.name}'")
            continue
        for key, motor_value in (("kp", joint.kp), ("kd", joint.kd)):
            trained = gains.get(key)
            if trained is None or abs(float(trained) - motor_value) > GAIN_TOLERANCE:
                problems.append(f"PD gain {key} of '{joint.name}': metadata {trained} != motor side "
                                f"{motor_value} (robot model)")
    if not contract.control_period_s > 0:
        problems.append(f"control_period_s must be > 0, got {contract.control_period_s}")
    low, high = contract.height_command_range_m
    if not low <= high:
        problems.append(f"height_command_range_m [{low}, {high}] is empty")
    if not contract.action_clip > 0:
        problems.append(f"action_clip must be > 0, got {contract.action_clip}")
    return problems


def network_problems(network: ActorNetwork, contract: PolicyContract) -> list[str]:
    problems = []
    if network.input_size is not None and network.input_size != contract.observation_size:
        problems.append(f"network input size {network.input_size} != metadata observation_size "
                        f"{contract.observation_size} (terms {[t.name for t in contract.observation_terms]})")
    if network.output_size is not None and network.output_size != contract.action_size:
        problems.append(f"network output size {network.output_size} != metadata action_size "
                        f"{contract.action_size}")
    if problems:
        return problems
    # The probe also covers networks that do not declare their sizes.
    try:
        out = network(np.zeros(contract.observation_size, dtype=np.float32))
    except Exception as error:
        return [f"network rejects an observation of size {contract.observation_size}: "
                f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"]
    if out.size != contract.action_size:
        problems.append(f"network output size {out.size} != metadata action_size "
                        f"{contract.action_size}")
    elif not np.all(np.isfinite(out)):
        problems.append(f"network output for a zero observation is not finite: {out.tolist()}")
    return problems


def joint_state_problems(contract: PolicyContract, reported_names) -> list[str]:
    """The joints ``joint_states`` reports must be the contract's (any order, matched by name)."""
    reported = list(reported_names)
    problems = []
    missing = [j for j in contract.joint_names if j not in reported]
    extra = [j for j in reported if j not in contract.joint_names]
    repeated = sorted({j for j in reported if reported.count(j) > 1})
    if missing:
        problems.append(f"joint_states lacks joints {missing} of the metadata")
    if extra:
        problems.append(f"joint_states reports joints {extra} that the metadata does not know")
    if repeated:
        problems.append(f"joint_states reports joints more than once: {repeated}")
    return problems


@dataclass
class LoadedActor:
    network: ActorNetwork
    contract: PolicyContract
    model_path: Path
    metadata_path: Path
    warmup_ms: float

    @property
    def fingerprint(self) -> str:
        return self.contract.fingerprint


def load_actor(model_path: Path, robot, metadata_path: Path | None = None,
               warmup_inferences: int = 20) -> LoadedActor:
    """Load network + contract, run every startup check, warm up; raise on any problem."""
    model_path = Path(model_path)
    metadata_path = metadata_path_for(model_path, metadata_path)
    if not metadata_path.is_file():
        raise ContractError(f"metadata {metadata_path} does not exist (every actor needs its "
                            "metadata.json; see docs/policy.md for writing one by hand)")
    contract = load_contract(metadata_path)
    problems = contract_problems(contract, robot)
    network = load_network(model_path)
    problems += network_problems(network, contract)
    if problems:
        raise ModelMismatchError(problems)
    zeros = np.zeros(contract.observation_size, dtype=np.float32)
    start = time.perf_counter()
    for _ in range(max(1, warmup_inferences)):
        network(zeros)
    warmup_ms = (time.perf_counter() - start) * 1e3
    return LoadedActor(network, contract, model_path, metadata_path, warmup_ms)
