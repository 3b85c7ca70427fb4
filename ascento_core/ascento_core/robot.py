"""The robot's constants, read from the twin's MJCF (the one source of truth).

Parsed with xml.etree so that the robot computer, the CAN driver and the policy node can use it
without MuJoCo. ``test/core/test_robot_model.py`` checks every figure against MuJoCo's compile.

Joint order everywhere (observation, action, commands, CAN map) is the MJCF actuator order.
"""
from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ascento_core.paths import robot_model_path


class RobotModelError(ValueError):
    pass


@dataclass(frozen=True)
class JointSpec:
    name: str
    control: str  # "position" (hip, knee: PD to a target angle) or "velocity" (wheel)
    range_rad: tuple[float, float] | None  # None for continuous wheels
    kp: float  # Nm/rad; 0 for velocity-controlled joints
    kd: float  # Nm s/rad
    torque_limit_nm: float
    speed_limit_rad_s: float
    damping_kd: float  # Nm s/rad used when commands stop
    default_position_rad: float


@dataclass(frozen=True)
class RobotSpec:
    joints: tuple[JointSpec, ...]
    height_command_range_m: tuple[float, float]
    default_base_height_m: float
    physics_timestep_s: float
    model_path: Path
    model_sha256: str

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def position_joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints if j.control == "position")

    @property
    def velocity_joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints if j.control == "velocity")

    @property
    def num_joints(self) -> int:
        return len(self.joints)

    def array(self, field: str) -> np.ndarray:
        return np.array([getattr(j, field) for j in self.joints], dtype=np.float64)

    @property
    def kp(self) -> np.ndarray:
        return self.array("kp")

    @property
    def kd(self) -> np.ndarray:
        return self.array("kd")

    @property
    def torque_limit_nm(self) -> np.ndarray:
        return self.array("torque_limit_nm")

    @property
    def speed_limit_rad_s(self) -> np.ndarray:
        return self.array("speed_limit_rad_s")

    @property
    def damping_kd(self) -> np.ndarray:
        return self.array("damping_kd")

    @property
    def default_position_rad(self) -> np.ndarray:
        return self.array("default_position_rad")

    @property
    def is_position_joint(self) -> np.ndarray:
        return np.array([j.control == "position" for j in self.joints])

    @property
    def position_lower_rad(self) -> np.ndarray:
        return np.array([j.range_rad[0] if j.range_rad else -np.inf for j in self.joints])

    @property
    def position_upper_rad(self) -> np.ndarray:
        return np.array([j.range_rad[1] if j.range_rad else np.inf for j in self.joints])

    def index(self, name: str) -> int:
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise RobotModelError(f"unknown joint '{name}'; known: {list(self.joint_names)}") from None


def _floats(text: str | None, what: str) -> list[float]:
    if text is None:
        raise RobotModelError(f"missing attribute: {what}")
    try:
        return [float(v) for v in text.split()]
    except ValueError:
        raise RobotModelError(f"{what}: not numbers: {text!r}") from None


def _numeric(root: ET.Element, name: str, size: int | None = None) -> list[float]:
    node = root.find(f"./custom/numeric[@name='{name}']")
    if node is None:
        raise RobotModelError(f"custom numeric '{name}' missing from the robot model")
    values = _floats(node.get("data"), f"custom numeric '{name}'")
    if size is not None and len(values) != size:
        raise RobotModelError(f"custom numeric '{name}' has {len(values)} values, expected {size}")
    return values


def parse_robot_model(path: Path) -> RobotSpec:
    raw = Path(path).read_bytes()
    root = ET.fromstring(raw)
    worldbody = root.find("worldbody")
    joints_xml = {j.get("name"): j for j in worldbody.iter("joint")}
    # Tree order of hinge joints = qpos order after the 7 free-joint coordinates.
    hinge_order = [j.get("name") for j in worldbody.iter("joint")]
    actuators = [a for a in root.find("actuator")]
    n = len(actuators)
    speed = _numeric(root, "motor_speed_limit_rad_s", n)
    damping = _numeric(root, "damping_kd", n)
    height_range = _numeric(root, "height_command_range_m", 2)

    home = root.find("./keyframe/key[@name='home']")
    if home is None:
        raise RobotModelError("keyframe 'home' (the default pose) missing from the robot model")
    qpos = _floats(home.get("qpos"), "keyframe home qpos")
    if len(qpos) != 7 + len(hinge_order):
        raise RobotModelError(f"keyframe home has {len(qpos)} qpos values, expected {7 + len(hinge_order)}")
    default_by_joint = dict(zip(hinge_order, qpos[7:]))

    joints = []
    for index, act in enumerate(actuators):
        name, joint = act.get("name"), act.get("joint")
        if name != joint:
            raise RobotModelError(f"actuator '{name}' drives joint '{joint}': names must match")
        if joint not in joints_xml:
            raise RobotModelError(f"actuator '{name}' drives unknown joint '{joint}'")
        force = _floats(act.get("forcerange"), f"actuator {name} forcerange")
        if len(force) != 2 or force[0] != -force[1]:
            raise RobotModelError(f"actuator {name}: forcerange must be symmetric, got {force}")
        if act.tag == "position":
            control, kp = "position", _floats(act.get("kp"), f"actuator {name} kp")[0]
            rng = _floats(joints_xml[joint].get("range"), f"joint {joint} range")
            range_rad = (rng[0], rng[1])
        elif act.tag == "velocity":
            control, kp, range_rad = "velocity", 0.0, None
        else:
            raise RobotModelError(f"actuator {name}: type <{act.tag}> not supported (position|velocity)")
        kd = _floats(act.get("kv"), f"actuator {name} kv")[0]
        joints.append(JointSpec(
            name=name, control=control, range_rad=range_rad, kp=kp, kd=kd,
            torque_limit_nm=force[1], speed_limit_rad_s=speed[index], damping_kd=damping[index],
            default_position_rad=default_by_joint[joint],
        ))
    option = root.find("option")
    timestep = float(option.get("timestep", "0.002")) if option is not None else 0.002
    return RobotSpec(
        joints=tuple(joints),
        height_command_range_m=(height_range[0], height_range[1]),
        default_base_height_m=qpos[2],
        physics_timestep_s=timestep,
        model_path=Path(path),
        model_sha256=hashlib.sha256(raw).hexdigest(),
    )


@lru_cache(maxsize=4)
def load_robot(path: str | None = None) -> RobotSpec:
    return parse_robot_model(Path(path) if path else robot_model_path())
