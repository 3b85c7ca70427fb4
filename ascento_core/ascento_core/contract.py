"""The policy contract: the metadata file exported with every actor (``metadata.json``).

It is the single source of truth for deployment: the policy node builds its observation, decodes
actions and checks the motor side from it alone. Format (JSON, format_version 1):

    format_version          1
    observation_terms       [{name, size, scale, noise, units, description}, ...] in order
    observation_size        sum of sizes (27 for the paper's actor)
    action_size             6
    joint_names             joint order of observations, actions and commands
    position_joint_names    the articulated joints, in joint order (observation term joint_positions)
    default_joint_positions_rad   {joint: rad} default pose (joint_positions are relative to it)
    actions                 [{joint, kind: position|velocity, scale, offset}, ...] in joint order:
                            position target = offset + scale * a (rad), offset = default pose;
                            velocity target = offset + scale * a (rad/s), offset = 0
    action_clip             |a| is clipped to this before decoding and before it is fed back
    pd_gains                {joint: {kp, kd}} the motors' PD gains (Nm/rad, Nm s/rad)
    torque_limits_nm        {joint: Nm}
    joint_position_limits_rad  {joint: [lo, hi]} for position joints
    wheel_speed_limits_rad_s   {joint: rad/s} for velocity joints
    control_period_s        0.02 (50 Hz)
    height_command_range_m  [lo, hi]
    goal_direction_clip_m   1.0
    joint_velocity_source   "finite_difference" (position change over one control period) or
                            "measured"
    robot_model_sha256      hash of the MJCF the actor was trained on ("" if hand-written)
    fingerprint             12 hex digits over the fields above that shape the observation/action
    training, evaluation    free-form records (config, git commit, env steps, wall time, results)
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

from ascento_core.observation import ACTOR_TERMS, GOAL_DIRECTION_CLIP_M, ObservationTerm

FORMAT_VERSION = 1
KNOWN_TERMS = {t.name: t for t in ACTOR_TERMS}
_FINGERPRINTED = (
    "observation_terms", "observation_size", "action_size", "joint_names", "position_joint_names",
    "default_joint_positions_rad", "actions", "action_clip", "control_period_s",
    "goal_direction_clip_m", "joint_velocity_source",
)


class ContractError(ValueError):
    pass


@dataclass
class PolicyContract:
    observation_terms: list[ObservationTerm]
    joint_names: list[str]
    position_joint_names: list[str]
    default_joint_positions_rad: dict[str, float]
    actions: list[dict]
    action_clip: float
    pd_gains: dict[str, dict[str, float]]
    torque_limits_nm: dict[str, float]
    joint_position_limits_rad: dict[str, list[float]]
    wheel_speed_limits_rad_s: dict[str, float]
    control_period_s: float
    height_command_range_m: list[float]
    goal_direction_clip_m: float = GOAL_DIRECTION_CLIP_M
    joint_velocity_source: str = "finite_difference"
    robot_model_sha256: str = ""
    training: dict = field(default_factory=dict)
    evaluation: dict = field(default_factory=dict)

    def __post_init__(self):
        # One spelling per number, so that the fingerprint does not depend on 5 vs 5.0.
        self.action_clip = float(self.action_clip)
        self.control_period_s = float(self.control_period_s)
        self.goal_direction_clip_m = float(self.goal_direction_clip_m)
        self.actions = [{**a, "scale": float(a["scale"]), "offset": float(a["offset"])}
                        for a in self.actions]
        self.default_joint_positions_rad = {k: float(v) for k, v in
                                            self.default_joint_positions_rad.items()}

    @property
    def observation_size(self) -> int:
        return sum(t.size for t in self.observation_terms)

    @property
    def action_size(self) -> int:
        return len(self.actions)

    def to_dict(self) -> dict:
        body = {
            "format_version": FORMAT_VERSION,
            "observation_terms": [t.as_dict() for t in self.observation_terms],
            "observation_size": self.observation_size,
            "action_size": self.action_size,
            "joint_names": list(self.joint_names),
            "position_joint_names": list(self.position_joint_names),
            "default_joint_positions_rad": dict(self.default_joint_positions_rad),
            "actions": [dict(a) for a in self.actions],
            "action_clip": self.action_clip,
            "pd_gains": self.pd_gains,
            "torque_limits_nm": self.torque_limits_nm,
            "joint_position_limits_rad": self.joint_position_limits_rad,
            "wheel_speed_limits_rad_s": self.wheel_speed_limits_rad_s,
            "control_period_s": self.control_period_s,
            "height_command_range_m": list(self.height_command_range_m),
            "goal_direction_clip_m": self.goal_direction_clip_m,
            "joint_velocity_source": self.joint_velocity_source,
            "robot_model_sha256": self.robot_model_sha256,
            "training": self.training,
            "evaluation": self.evaluation,
        }
        body["fingerprint"] = fingerprint(body)
        return body

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=2, sort_keys=False) + "\n")

    @property
    def fingerprint(self) -> str:
        return fingerprint(self.to_dict())


def fingerprint(body: dict) -> str:
    canonical = json.dumps({k: body[k] for k in _FINGERPRINTED}, sort_keys=True,
                           separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:12]


def _require(body: dict, key: str, kind):
    if key not in body:
        raise ContractError(f"metadata: missing key '{key}'")
    if not isinstance(body[key], kind):
        raise ContractError(f"metadata: key '{key}' must be {kind}, got {type(body[key]).__name__}")
    return body[key]


def contract_from_dict(body: dict, *, check_fingerprint: bool = True) -> PolicyContract:
    version = _require(body, "format_version", int)
    if version != FORMAT_VERSION:
        raise ContractError(f"metadata: format_version {version} not supported ({FORMAT_VERSION})")
    terms = []
    for index, raw in enumerate(_require(body, "observation_terms", list)):
        name = raw.get("name")
        if name not in KNOWN_TERMS:
            raise ContractError(f"metadata: observation_terms[{index}] '{name}' is not a known "
                                f"term; known: {sorted(KNOWN_TERMS)}")
        try:
            terms.append(ObservationTerm(name=name, size=int(raw["size"]), scale=float(raw["scale"]),
                                         noise=float(raw.get("noise", 0.0)),
                                         units=str(raw.get("units", "")),
                                         description=str(raw.get("description", ""))))
        except KeyError as missing:
            raise ContractError(f"metadata: observation_terms[{index}] lacks {missing}") from None
    joints = _require(body, "joint_names", list)
    actions = _require(body, "actions", list)
    if [a.get("joint") for a in actions] != joints:
        raise ContractError(f"metadata: actions joints {[a.get('joint') for a in actions]} "
                            f"differ from joint_names {joints}")
    for a in actions:
        if a.get("kind") not in ("position", "velocity"):
            raise ContractError(f"metadata: action for '{a.get('joint')}' has kind "
                                f"{a.get('kind')!r}, expected 'position' or 'velocity'")
    contract = PolicyContract(
        observation_terms=terms,
        joint_names=joints,
        position_joint_names=_require(body, "position_joint_names", list),
        default_joint_positions_rad=_require(body, "default_joint_positions_rad", dict),
        actions=actions,
        action_clip=float(_require(body, "action_clip", (int, float))),
        pd_gains=_require(body, "pd_gains", dict),
        torque_limits_nm=_require(body, "torque_limits_nm", dict),
        joint_position_limits_rad=_require(body, "joint_position_limits_rad", dict),
        wheel_speed_limits_rad_s=_require(body, "wheel_speed_limits_rad_s", dict),
        control_period_s=float(_require(body, "control_period_s", (int, float))),
        height_command_range_m=_require(body, "height_command_range_m", list),
        goal_direction_clip_m=float(body.get("goal_direction_clip_m", GOAL_DIRECTION_CLIP_M)),
        joint_velocity_source=str(body.get("joint_velocity_source", "finite_difference")),
        robot_model_sha256=str(body.get("robot_model_sha256", "")),
        training=body.get("training", {}),
        evaluation=body.get("evaluation", {}),
    )
    for key, expected in (("observation_size", contract.observation_size),
                          ("action_size", contract.action_size)):
        if key in body and body[key] != expected:
            raise ContractError(f"metadata: {key} is {body[key]} but the terms/actions add up to "
                                f"{expected}")
    if contract.joint_velocity_source not in ("finite_difference", "measured"):
        raise ContractError("metadata: joint_velocity_source must be 'finite_difference' or "
                            f"'measured', got {contract.joint_velocity_source!r}")
    if check_fingerprint and "fingerprint" in body and body["fingerprint"] != contract.fingerprint:
        raise ContractError(f"metadata: fingerprint {body['fingerprint']} does not match the "
                            f"contents ({contract.fingerprint}): the file was edited by hand; "
                            "remove the fingerprint key to accept the edit")
    return contract


def load_contract(path: Path) -> PolicyContract:
    try:
        body = json.loads(Path(path).read_text())
    except json.JSONDecodeError as error:
        raise ContractError(f"metadata {path}: not valid JSON: {error}") from None
    return contract_from_dict(body)


def contract_for_robot(robot, *, action_scale_position_rad: float, action_scale_velocity_rad_s: float,
                       action_clip: float, control_period_s: float, terms=ACTOR_TERMS,
                       joint_velocity_source: str = "finite_difference") -> PolicyContract:
    """The contract of an actor trained on ``robot`` (an ascento_core.robot.RobotSpec)."""
    actions = []
    for j in robot.joints:
        if j.control == "position":
            actions.append({"joint": j.name, "kind": "position",
                            "scale": action_scale_position_rad, "offset": j.default_position_rad})
        else:
            actions.append({"joint": j.name, "kind": "velocity",
                            "scale": action_scale_velocity_rad_s, "offset": 0.0})
    return PolicyContract(
        observation_terms=list(terms),
        joint_names=list(robot.joint_names),
        position_joint_names=list(robot.position_joint_names),
        default_joint_positions_rad={j.name: j.default_position_rad for j in robot.joints
                                     if j.control == "position"},
        actions=actions,
        action_clip=action_clip,
        pd_gains={j.name: {"kp": j.kp, "kd": j.kd} for j in robot.joints},
        torque_limits_nm={j.name: j.torque_limit_nm for j in robot.joints},
        joint_position_limits_rad={j.name: list(j.range_rad) for j in robot.joints if j.range_rad},
        wheel_speed_limits_rad_s={j.name: j.speed_limit_rad_s for j in robot.joints
                                  if j.control == "velocity"},
        control_period_s=control_period_s,
        height_command_range_m=list(robot.height_command_range_m),
        joint_velocity_source=joint_velocity_source,
        robot_model_sha256=robot.model_sha256,
    )
