"""Model loading (TorchScript, ONNX, rsl_rl exports + hand-written metadata) and refusals."""
import json

import numpy as np
import pytest
import torch

from ascento_core.contract import ContractError
from ascento_core.robot import load_robot
from ascento_policy.model import (ModelMismatchError, joint_state_problems, load_actor,
                                  load_network)
from policy_actors import reference_action, robot_contract, small_mlp, write_actor


@pytest.mark.parametrize("kind", ["torchscript", "onnx"])
def test_loads_both_formats_and_infers_like_torch(tmp_path, kind):
    net = small_mlp(seed=3)
    path = write_actor(tmp_path, kind, net)
    actor = load_actor(path, load_robot())
    assert actor.network.kind == kind
    assert actor.network.input_size == 27 and actor.network.output_size == 6
    observation = np.linspace(-1, 1, 27).astype(np.float32)
    np.testing.assert_allclose(actor.network(observation), reference_action(net, observation),
                               rtol=1e-5, atol=1e-6)
    assert actor.fingerprint == robot_contract().fingerprint
    assert len(actor.fingerprint) == 12


def refusal(tmp_path, kind="torchscript", **kwargs) -> str:
    path = write_actor(tmp_path, kind, **kwargs)
    with pytest.raises((ModelMismatchError, ContractError)) as error:
        load_actor(path, load_robot())
    return str(error.value)


@pytest.mark.parametrize("kind", ["torchscript", "onnx"])
def test_refuses_wrong_input_size(tmp_path, kind):
    message = refusal(tmp_path, kind, net=small_mlp(inputs=30))
    assert "network input size 30 != metadata observation_size 27" in message


@pytest.mark.parametrize("kind", ["torchscript", "onnx"])
def test_refuses_wrong_output_size(tmp_path, kind):
    message = refusal(tmp_path, kind, net=small_mlp(outputs=4))
    assert "network output size 4 != metadata action_size 6" in message


def test_refuses_unknown_observation_term(tmp_path):
    body = robot_contract().to_dict()
    body["observation_terms"][0]["name"] = "base_linear_velocity"
    del body["fingerprint"]
    message = refusal(tmp_path, metadata=body)
    assert "'base_linear_velocity' is not a known term" in message


def test_refuses_wrong_term_size(tmp_path):
    body = robot_contract().to_dict()
    body["observation_terms"][6]["size"] = 6  # joint_positions with wheels, 4 position joints
    del body["fingerprint"]
    body.pop("observation_size")
    message = refusal(tmp_path, metadata=body, net=small_mlp(inputs=29))
    assert "observation term 'joint_positions' has size 6, but it is 4 values here" in message


def test_refuses_pd_gain_mismatch_naming_joint_and_values(tmp_path):
    body = robot_contract().to_dict()
    body["pd_gains"]["left_knee"]["kp"] = 30.0
    body["pd_gains"]["right_wheel"]["kd"] = 0.5
    del body["fingerprint"]  # gains are not fingerprinted, but keep the file honest
    message = refusal(tmp_path, metadata=body)
    assert "PD gain kp of 'left_knee': metadata 30.0 != motor side 40.0 (robot model)" in message
    assert "PD gain kd of 'right_wheel': metadata 0.5 != motor side 1.0 (robot model)" in message


def test_refuses_joint_names_of_another_robot(tmp_path):
    body = robot_contract().to_dict()
    body["joint_names"][0] = "left_hip_pitch"
    body["actions"][0]["joint"] = "left_hip_pitch"
    del body["fingerprint"]
    message = refusal(tmp_path, metadata=body)
    assert "metadata joint_names" in message and "left_hip_pitch" in message


def test_refuses_edited_metadata_with_stale_fingerprint(tmp_path):
    body = robot_contract().to_dict()
    body["action_clip"] = 1.0
    message = refusal(tmp_path, metadata=body)
    assert "does not match the contents" in message


def test_refuses_missing_metadata_and_unknown_format(tmp_path):
    path = write_actor(tmp_path, "torchscript")
    (tmp_path / "metadata.json").unlink()
    with pytest.raises(ContractError, match="metadata.json does not exist"):
        load_actor(path, load_robot())
    other = tmp_path / "policy.pkl"
    other.write_bytes(b"x")
    with pytest.raises(ContractError, match="unknown format '.pkl'"):
        load_network(other)


def test_joint_states_names_must_match():
    contract = robot_contract()
    names = list(contract.joint_names)
    assert joint_state_problems(contract, reversed(names)) == []
    problems = joint_state_problems(contract, names[:5] + ["tail"])
    assert problems == ["joint_states lacks joints ['right_wheel'] of the metadata",
                        "joint_states reports joints ['tail'] that the metadata does not know"]


def test_collects_every_problem_at_once(tmp_path):
    body = robot_contract().to_dict()
    body["pd_gains"]["left_hip"]["kp"] = 1.0
    del body["fingerprint"]
    message = refusal(tmp_path, metadata=body, net=small_mlp(outputs=5))
    assert "PD gain kp of 'left_hip'" in message and "network output size 5" in message


def rsl_rl_policy(obs_dim=27, actions=6):
    from tensordict import TensorDict
    from rsl_rl.models import MLPModel

    obs = TensorDict({"policy": torch.zeros(1, obs_dim)}, batch_size=[1])
    return MLPModel(obs, {"actor": ["policy"]}, "actor", actions, hidden_dims=[32, 32],
                    obs_normalization=True)


@pytest.mark.parametrize("kind", ["torchscript", "onnx"])
def test_accepts_rsl_rl_export_with_hand_written_metadata(tmp_path, kind):
    """An rsl_rl actor exported by its runner's code path (as_jit / as_onnx), with the
    docs/policy.md example metadata (no fingerprint: written by hand)."""
    try:
        model = rsl_rl_policy()
    except Exception as error:  # the API of another rsl_rl release
        pytest.fail(f"rsl_rl MLPModel could not be built: {error}")
    model.eval()
    if kind == "torchscript":
        path = tmp_path / "policy.pt"
        torch.jit.script(model.as_jit()).save(str(path))
    else:
        path = tmp_path / "policy.onnx"
        exportable = model.as_onnx(verbose=False)
        exportable.eval()
        torch.onnx.export(exportable, exportable.get_dummy_inputs(), str(path),
                          input_names=exportable.input_names,
                          output_names=exportable.output_names, dynamo=False)
    from docs_example import HAND_WRITTEN_METADATA

    body = json.loads(HAND_WRITTEN_METADATA)
    (tmp_path / "metadata.json").write_text(json.dumps(body))
    actor = load_actor(path, load_robot())
    assert actor.contract.observation_size == 27
    assert actor.network(np.zeros(27, np.float32)).shape == (6,)
