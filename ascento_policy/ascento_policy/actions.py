"""Raw action -> joint targets through the contract's scales and offsets, clamped with counters.

position target = offset + scale * a (rad) for position joints, clamped to the joint range;
velocity target = offset + scale * a (rad/s) for velocity joints, clamped to the motor's speed
limit. |a| is first clipped to the contract's action_clip (as in training; the clipped action is
what is fed back as last_action). Limits come from the robot model (the motor side), not from
the metadata, so that a hand-written metadata file can never widen them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ascento_core.contract import PolicyContract


@dataclass
class JointTargets:
    """Targets in contract joint order (the node maps them to names)."""

    position_rad: np.ndarray  # position joints: target; velocity joints: 0 (kp = 0 there)
    velocity_rad_s: np.ndarray  # velocity joints: target; position joints: 0


@dataclass
class ActionCounters:
    action_clipped: int = 0  # action elements beyond action_clip
    clamped_position: int = 0  # position targets outside the joint range
    clamped_velocity: int = 0  # wheel speed targets beyond the motor limit
    per_joint: dict = field(default_factory=dict)


class ActionDecoder:
    def __init__(self, contract: PolicyContract, robot):
        self.contract = contract
        self.joint_names = list(contract.joint_names)
        specs = [robot.joints[robot.index(j)] for j in self.joint_names]
        self.is_position = np.array([a["kind"] == "position" for a in contract.actions])
        self.scale = np.array([a["scale"] for a in contract.actions], dtype=np.float64)
        self.offset = np.array([a["offset"] for a in contract.actions], dtype=np.float64)
        self.lower_rad = np.array([s.range_rad[0] if s.range_rad else -np.inf for s in specs])
        self.upper_rad = np.array([s.range_rad[1] if s.range_rad else np.inf for s in specs])
        self.speed_limit_rad_s = np.array([s.speed_limit_rad_s for s in specs])
        self.action_clip = float(contract.action_clip)
        self.counters = ActionCounters(per_joint={j: 0 for j in self.joint_names})

    def clip(self, raw_action: np.ndarray) -> np.ndarray:
        action = np.asarray(raw_action, dtype=np.float64)
        if action.shape != (len(self.joint_names),):
            raise ValueError(f"action has shape {action.shape}, contract has "
                             f"{len(self.joint_names)} actions")
        # ndarray methods and count_nonzero: the np.* wrappers cost more than the 6-value work.
        self.counters.action_clipped += int(np.count_nonzero(np.abs(action) > self.action_clip))
        return action.clip(-self.action_clip, self.action_clip)

    def decode(self, clipped_action: np.ndarray) -> JointTargets:
        target = self.offset + self.scale * np.asarray(clipped_action, dtype=np.float64)
        position = np.where(self.is_position, target, 0.0)
        velocity = np.where(self.is_position, 0.0, target)
        clamped_position = position.clip(self.lower_rad, self.upper_rad)
        clamped_velocity = velocity.clip(-self.speed_limit_rad_s, self.speed_limit_rad_s)
        position_hits = clamped_position != position
        velocity_hits = clamped_velocity != velocity
        hits = position_hits | velocity_hits
        if hits.any():
            self.counters.clamped_position += int(np.count_nonzero(position_hits))
            self.counters.clamped_velocity += int(np.count_nonzero(velocity_hits))
            for index in np.flatnonzero(hits):
                self.counters.per_joint[self.joint_names[index]] += 1
        return JointTargets(clamped_position, clamped_velocity)

    def default_targets(self, measured_position_rad: np.ndarray, fraction: float) -> JointTargets:
        """Soft start: blend from the measured pose to the default pose (wheels held at 0 rad/s).

        ``kp*((q + s*(p - q)) - q) = s*kp*(p - q)``: the same torque as ramping kp from 0 to kp.
        """
        s = float(np.clip(fraction, 0.0, 1.0))
        q = np.asarray(measured_position_rad, dtype=np.float64)
        blended = np.where(self.is_position, q + s * (self.offset - q), 0.0)
        clamped = np.clip(blended, self.lower_rad, self.upper_rad)
        hits = clamped != blended
        self.counters.clamped_position += int(hits.sum())
        return JointTargets(clamped, np.zeros_like(clamped))
