"""The policy contract (metadata.json): round trip, fingerprint, refusals naming what differs."""
import json

import pytest

from ascento_core.contract import ContractError, contract_for_robot, contract_from_dict, load_contract
from ascento_core.robot import load_robot


def _contract():
    return contract_for_robot(load_robot(), action_scale_position_rad=0.5,
                              action_scale_velocity_rad_s=15.0, action_clip=4,
                              control_period_s=0.02)


def test_round_trip_keeps_fingerprint(tmp_path):
    contract = _contract()
    path = tmp_path / "metadata.json"
    contract.save(path)
    loaded = load_contract(path)
    assert loaded.fingerprint == contract.fingerprint
    assert loaded.observation_size == 27 and loaded.action_size == 6
    body = json.loads(path.read_text())
    assert body["joint_names"][4:] == ["left_wheel", "right_wheel"]
    assert body["actions"][0] == {"joint": "left_hip", "kind": "position", "scale": 0.5, "offset": -0.6}
    assert body["actions"][5]["kind"] == "velocity"
    assert body["pd_gains"]["left_knee"] == {"kp": 40.0, "kd": 1.0}
    assert len(body["fingerprint"]) == 12


def test_fingerprint_changes_with_layout_but_not_with_records():
    a = _contract()
    b = _contract()
    b.training = {"env_steps": 123}
    assert a.fingerprint == b.fingerprint
    c = _contract()
    c.observation_terms = list(reversed(c.observation_terms))
    assert c.fingerprint != a.fingerprint
    d = _contract()
    d.actions[4] = {**d.actions[4], "scale": 10.0}
    assert d.fingerprint != a.fingerprint


def test_hand_edit_without_new_fingerprint_is_refused():
    body = _contract().to_dict()
    body["observation_terms"][0]["scale"] = 1.0
    with pytest.raises(ContractError, match="fingerprint"):
        contract_from_dict(body)
    body.pop("fingerprint")
    assert contract_from_dict(body).observation_terms[0].scale == 1.0


@pytest.mark.parametrize("edit, message", [
    (lambda b: b["observation_terms"].append({"name": "foot_contacts", "size": 2, "scale": 1}),
     "'foot_contacts' is not a known term"),
    (lambda b: b.pop("pd_gains"), "missing key 'pd_gains'"),
    (lambda b: b.update(observation_size=30), "observation_size is 30"),
    (lambda b: b["actions"].reverse(), "differ from joint_names"),
    (lambda b: b["actions"][0].update(kind="torque"), "kind 'torque'"),
    (lambda b: b.update(format_version=7), "format_version 7"),
    (lambda b: b.update(joint_velocity_source="guess"), "joint_velocity_source"),
])
def test_bad_metadata_names_the_problem(edit, message):
    body = _contract().to_dict()
    body.pop("fingerprint")
    edit(body)
    with pytest.raises(ContractError, match=message):
        contract_from_dict(body)
