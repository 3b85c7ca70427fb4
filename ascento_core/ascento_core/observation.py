"""The actor's observation, written once: used by training (batched) and the policy node (N=1).

Order, sizes and scales follow the paper's Table "Observation & Privileged Information". The
noise figures are that table's column read as legged_gym's absolute noise amplitudes in physical
units (0.2 rad/s, 0.05, 0.01 rad, 1.5 rad/s): uniform in [-a, a], added before scaling, actor only.

All inputs are batched float arrays with a leading batch axis; see ``ActorObservationInputs``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ascento_core.math3d import projected_gravity, quat_rotate_inverse, quat_from_yaw, wrap_angle


@dataclass(frozen=True)
class ObservationTerm:
    name: str
    size: int
    scale: float
    noise: float  # uniform noise amplitude in physical units, before scaling (training only)
    units: str
    description: str

    def as_dict(self) -> dict:
        return {"name": self.name, "size": self.size, "scale": self.scale, "noise": self.noise,
                "units": self.units, "description": self.description}


ACTOR_TERMS: tuple[ObservationTerm, ...] = (
    ObservationTerm("base_angular_velocity", 3, 0.25, 0.2, "rad/s",
                    "IMU angular velocity, base frame"),
    ObservationTerm("projected_gravity", 3, 1.0, 0.05, "1",
                    "unit gravity direction in the base frame, from the IMU orientation"),
    ObservationTerm("goal_direction", 2, 1.0, 0.0, "m",
                    "goal position relative to the base in the heading (yaw) frame, its norm "
                    "clipped to goal_direction_clip_m; (0, 0) means hold position"),
    ObservationTerm("heading_error", 1, 1.0, 0.0, "rad", "goal heading minus base yaw, wrapped"),
    ObservationTerm("height_command", 1, 1.0, 0.0, "m", "base height target above ground"),
    ObservationTerm("stair_mode", 1, 1.0, 0.0, "1", "terrain boolean: 1 on stairs, else 0"),
    ObservationTerm("joint_positions", 4, 1.0, 0.01, "rad",
                    "articulated joint positions minus the default pose, joint order"),
    ObservationTerm("joint_velocities", 6, 0.05, 1.5, "rad/s",
                    "all joint velocities, joint order (finite difference over one period)"),
    ObservationTerm("last_action", 6, 1.0, 0.0, "1", "previous raw action, joint order"),
)
ACTOR_TERM_NAMES = tuple(t.name for t in ACTOR_TERMS)
GOAL_DIRECTION_CLIP_M = 1.0


def observation_size(terms=ACTOR_TERMS) -> int:
    return sum(t.size for t in terms)


def term_slices(terms=ACTOR_TERMS) -> dict[str, slice]:
    slices, start = {}, 0
    for t in terms:
        slices[t.name] = slice(start, start + t.size)
        start += t.size
    return slices


def observation_labels(terms=ACTOR_TERMS) -> list[str]:
    """One label per element, e.g. 'joint_velocities[3]' (for recordings and debug topics)."""
    return [f"{t.name}[{i}]" for t in terms for i in range(t.size)]


@dataclass
class ActorObservationInputs:
    """Physical quantities, batch axis first, SI units, joint order of the robot model."""

    base_angular_velocity: np.ndarray  # (N, 3) rad/s, base frame
    base_quat_wxyz: np.ndarray  # (N, 4) base orientation in the world (only tilt matters)
    goal_direction: np.ndarray  # (N, 2) m, heading frame, already clipped (see goal_direction())
    heading_error: np.ndarray  # (N,) rad
    height_command: np.ndarray  # (N,) m
    stair_mode: np.ndarray  # (N,) 0 or 1
    joint_positions: np.ndarray  # (N, 4) rad, articulated joints, minus default pose
    joint_velocities: np.ndarray  # (N, 6) rad/s
    last_action: np.ndarray  # (N, 6)


def goal_direction(goal_xy_world: np.ndarray, base_xy_world: np.ndarray, base_yaw: np.ndarray,
                   clip_m: float = GOAL_DIRECTION_CLIP_M) -> np.ndarray:
    """Goal relative to the base in the heading frame, norm clipped to ``clip_m``."""
    rel = np.asarray(goal_xy_world, dtype=np.float64) - np.asarray(base_xy_world, dtype=np.float64)
    rel3 = np.concatenate([rel, np.zeros(rel.shape[:-1] + (1,))], axis=-1)
    local = quat_rotate_inverse(quat_from_yaw(base_yaw), rel3)[..., :2]
    return clip_norm(local, clip_m)


def clip_norm(vec: np.ndarray, max_norm: float) -> np.ndarray:
    norm = np.linalg.norm(vec, axis=-1, keepdims=True)
    return vec * np.minimum(1.0, max_norm / np.maximum(norm, 1e-9))


def heading_error(goal_yaw: np.ndarray, base_yaw: np.ndarray) -> np.ndarray:
    return wrap_angle(np.asarray(goal_yaw) - np.asarray(base_yaw))


def raw_terms(inputs: ActorObservationInputs) -> dict[str, np.ndarray]:
    """Unscaled term values, (N, size) each, in ACTOR_TERMS order."""
    n = inputs.base_angular_velocity.shape[0]
    column = lambda x: np.asarray(x, dtype=np.float64).reshape(n, 1)  # noqa: E731
    return {
        "base_angular_velocity": np.asarray(inputs.base_angular_velocity, dtype=np.float64),
        "projected_gravity": projected_gravity(inputs.base_quat_wxyz),
        "goal_direction": np.asarray(inputs.goal_direction, dtype=np.float64),
        "heading_error": column(inputs.heading_error),
        "height_command": column(inputs.height_command),
        "stair_mode": column(inputs.stair_mode),
        "joint_positions": np.asarray(inputs.joint_positions, dtype=np.float64),
        "joint_velocities": np.asarray(inputs.joint_velocities, dtype=np.float64),
        "last_action": np.asarray(inputs.last_action, dtype=np.float64),
    }


def assemble(terms_raw: dict[str, np.ndarray], terms=ACTOR_TERMS,
             rng: np.random.Generator | None = None, noise_level: float = 0.0) -> np.ndarray:
    """Concatenate terms in contract order, adding uniform noise (training) and scaling.

    ``terms_raw`` must hold exactly the contract's terms with the contract's sizes: anything else
    raises, so an observation can never be assembled in another order or shape.
    """
    expected = [t.name for t in terms]
    if set(terms_raw) != set(expected):
        raise ValueError(f"observation terms {sorted(terms_raw)} differ from the contract {expected}")
    parts = []
    for t in terms:
        value = np.asarray(terms_raw[t.name], dtype=np.float64)
        if value.ndim != 2 or value.shape[1] != t.size:
            raise ValueError(f"term '{t.name}' has shape {value.shape}, contract size is {t.size}")
        if rng is not None and noise_level > 0.0 and t.noise > 0.0:
            value = value + rng.uniform(-1.0, 1.0, value.shape) * (t.noise * noise_level)
        parts.append(value * t.scale)
    return np.concatenate(parts, axis=1).astype(np.float32)


def build_actor_observation(inputs: ActorObservationInputs, terms=ACTOR_TERMS,
                            rng: np.random.Generator | None = None,
                            noise_level: float = 0.0) -> np.ndarray:
    return assemble(raw_terms(inputs), terms, rng, noise_level)
