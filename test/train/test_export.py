"""Export fidelity (TorchScript and ONNX equal the torch actor within 1e-5) and refusals."""
import json

import numpy as np
import onnxruntime as ort
import pytest
import torch

from ascento_core.contract import load_contract
from ascento_train.env import actor_contract
from ascento_train.export import (ExportError, actor_mean, build_actor_model,
                                  check_checkpoint_layout, export_actor, export_random_actor,
                                  load_exported, random_observations)

from conftest import small_config


def trained_like_actor(seed=0):
    torch.manual_seed(seed)
    actor = build_actor_model(27, 6, [64, 32])
    # A non-trivial normalizer, as after training.
    actor.obs_normalizer.train()
    actor.obs_normalizer.update(torch.randn(256, 27) * 3.0 + 1.0)
    return actor


def test_torchscript_and_onnx_equal_the_torch_actor(tmp_path):
    actor = trained_like_actor()
    contract = actor_contract(small_config())
    export_actor(actor, contract, tmp_path)
    x = torch.from_numpy(random_observations(512, 27, seed=3) * 2.0)
    reference = actor_mean(actor, x).numpy()
    scripted, loaded_contract = load_exported(tmp_path)
    np.testing.assert_allclose(scripted(x).detach().numpy(), reference, atol=1e-5, rtol=0)
    session = ort.InferenceSession(str(tmp_path / "actor.onnx"))
    onnx_out = session.run(None, {"obs": x.numpy()})[0]
    np.testing.assert_allclose(onnx_out, reference, atol=1e-5, rtol=0)
    assert loaded_contract.fingerprint == contract.fingerprint
    body = json.loads((tmp_path / "metadata.json").read_text())
    for key in ("observation_terms", "joint_names", "default_joint_positions_rad", "actions",
                "pd_gains", "control_period_s", "height_command_range_m", "robot_model_sha256",
                "fingerprint"):
        assert key in body
    # The normalizer is inside the export: a shifted input gives a different output.
    assert not np.allclose(scripted(x + 1.0).detach().numpy(), reference, atol=1e-3)


def test_random_actor_helper_gives_valid_metadata(tmp_path):
    contract = export_random_actor(tmp_path)
    assert load_contract(tmp_path / "metadata.json").fingerprint == contract.fingerprint
    module, _ = load_exported(tmp_path)
    assert module(torch.zeros(2, 27)).shape == (2, 6)


def test_export_refuses_a_checkpoint_with_another_observation_layout():
    contract = actor_contract(small_config())
    good = {"observation_terms": [t.as_dict() for t in contract.observation_terms]}
    check_checkpoint_layout(good, contract)
    swapped = dict(good)
    swapped["observation_terms"] = list(reversed(good["observation_terms"]))
    with pytest.raises(ExportError, match="observation layout differs"):
        check_checkpoint_layout(swapped, contract)
    rescaled = json.loads(json.dumps(good))
    rescaled["observation_terms"][7]["scale"] = 0.1
    with pytest.raises(ExportError, match="joint_velocities"):
        check_checkpoint_layout(rescaled, contract)


def test_export_refuses_an_actor_of_the_wrong_input_size(tmp_path):
    actor = build_actor_model(26, 6, [16])
    with pytest.raises(ExportError, match="input size 26"):
        export_actor(actor, actor_contract(small_config()), tmp_path)


def test_stair_mode_note_says_how_training_set_the_boolean():
    from ascento_train.export import stair_mode_note

    assert stair_mode_note({"ablation": {"no_bool": True}}).startswith("stair_mode was always 0")
    assert "20 % of the episodes elsewhere" in stair_mode_note(
        {"task": {"stair_mode_on_other_terrains_fraction": 0.2}})
    assert stair_mode_note({}) == "stair_mode = 1 on the stairs columns, 0 elsewhere"
