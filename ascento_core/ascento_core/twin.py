"""Build the MuJoCo model of the robot twin standing on a terrain (sim node and training).

Terrain geoms take the MJCF's default class ``terrain`` (contact type, friction, colour), so
the robot model stays the one source of contact parameters; ``friction`` overrides the sliding
friction of every terrain geom (domain randomisation, the critic's friction input). Terrain geoms
carry a higher contact priority than the robot's, so a wheel-terrain contact uses the terrain's
friction (MuJoCo otherwise takes the larger of the two).
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from ascento_core.paths import robot_model_path
from ascento_core.terrain import Terrain, TerrainError

TERRAIN_CLASS = "terrain"
HFIELD_BASE_THICKNESS_M = 0.1  # solid below the heightfield's lowest point (no tunnelling)
MIN_HFIELD_SPAN_M = 1e-3  # MuJoCo needs a positive elevation size even for a flat grid
MAX_SLIDING_FRICTION = 5.0


def terrain_geom_names(model: mujoco.MjModel) -> list[str]:
    """Names of the geoms build_twin added for the terrain (ground, boxes, heightfield)."""
    names = [model.geom(i).name for i in range(model.ngeom)]
    return [n for n in names if n == "ground" or n.startswith("terrain_")]


def build_twin_spec(terrain: Terrain, robot_xml: Path | None = None,
                    friction: float | None = None) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(robot_xml or robot_model_path()))
    terrain_default = spec.find_default(TERRAIN_CLASS)
    if terrain_default is None:
        raise TerrainError(f"robot model {robot_xml or robot_model_path()} has no default class "
                           f"'{TERRAIN_CLASS}' for terrain geoms")
    if friction is not None:
        friction = float(friction)
        if not 0.0 < friction <= MAX_SLIDING_FRICTION:  # also rejects NaN
            raise TerrainError(f"friction = {friction} out of range (0, {MAX_SLIDING_FRICTION}]")
    world = spec.worldbody
    half = terrain.extent_m / 2.0
    added = []
    if terrain.ground_plane:
        added.append(world.add_geom(default=terrain_default, name="ground",
                                    type=mujoco.mjtGeom.mjGEOM_PLANE, size=[half, half, 0.05],
                                    material="grid"))
    for index, box in enumerate(terrain.boxes):
        added.append(world.add_geom(default=terrain_default, name=f"terrain_box_{index}",
                                    type=mujoco.mjtGeom.mjGEOM_BOX, size=list(box.half_size),
                                    pos=list(box.center), quat=list(box.quat_wxyz())))
    if terrain.heightfield is not None:
        hf = terrain.heightfield
        heights = np.asarray(hf.heights_m, dtype=np.float64)
        if heights.ndim != 2 or min(heights.shape) < 2 or not np.all(np.isfinite(heights)):
            raise TerrainError(f"heightfield needs a finite (nrow >= 2, ncol >= 2) grid, "
                               f"got shape {heights.shape}")
        low, high = float(heights.min()), float(heights.max())
        span = high - low
        # MuJoCo normalises the elevation data to [0, 1] and scales it by size[2]; a flat grid
        # stays all zeros, so any positive size gives the same surface at z = low.
        normalised = (heights - low) / span if span > 0.0 else np.zeros_like(heights)
        spec.add_hfield(name="terrain_hfield", nrow=heights.shape[0], ncol=heights.shape[1],
                        size=[hf.size_xy[0] / 2.0, hf.size_xy[1] / 2.0,
                              max(span, MIN_HFIELD_SPAN_M), HFIELD_BASE_THICKNESS_M],
                        userdata=normalised.ravel().tolist())
        added.append(world.add_geom(default=terrain_default, name="terrain_hfield",
                                    type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain_hfield",
                                    pos=[hf.origin_xy[0], hf.origin_xy[1], low]))
    # MuJoCo mixes two geoms' friction by taking the maximum unless priorities differ; the
    # terrain outranks every robot geom so that its friction is the contact's friction.
    priority = 1 + max((g.priority for g in spec.geoms if g not in added), default=0)
    for geom in added:
        geom.priority = priority
        if friction is not None:
            geom.friction = [friction, geom.friction[1], geom.friction[2]]
    return spec


def build_twin(terrain: Terrain, robot_xml: Path | None = None,
               friction: float | None = None) -> mujoco.MjModel:
    """Robot + terrain in one compiled model; the robot stands where the MJCF puts it."""
    return build_twin_spec(terrain, robot_xml, friction).compile()

