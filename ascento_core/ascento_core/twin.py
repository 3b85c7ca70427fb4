"""Build the MuJoCo model of the robot twin standing on a terrain (sim node and training)."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from ascento_core.paths import robot_model_path
from ascento_core.terrain import Terrain


def build_twin_spec(terrain: Terrain, robot_xml: Path | None = None) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(robot_xml or robot_model_path()))
    world = spec.worldbody
    half = terrain.extent_m / 2.0
    if terrain.ground_plane:
        world.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[half, half, 0.05],
                       contype=0, conaffinity=1, material="grid")
    for index, box in enumerate(terrain.boxes):
        world.add_geom(name=f"terrain_box_{index}", type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=list(box.half_size), pos=list(box.center),
                       quat=[np.cos(box.yaw_rad / 2), 0.0, 0.0, np.sin(box.yaw_rad / 2)],
                       contype=0, conaffinity=1, rgba=[0.55, 0.55, 0.5, 1.0])
    if terrain.heightfield is not None:
        hf = terrain.heightfield
        heights = np.asarray(hf.heights_m, dtype=np.float64)
        low, high = float(heights.min()), float(heights.max())
        span = max(high - low, 1e-3)
        base_thickness = 0.1
        spec.add_hfield(name="terrain_hfield", nrow=heights.shape[0], ncol=heights.shape[1],
                        size=[hf.size_xy[0] / 2, hf.size_xy[1] / 2, span, base_thickness],
                        userdata=((heights - low) / span).ravel().tolist())
        world.add_geom(name="terrain_hfield", type=mujoco.mjtGeom.mjGEOM_HFIELD,
                       hfieldname="terrain_hfield", pos=[hf.origin_xy[0], hf.origin_xy[1], low],
                       contype=0, conaffinity=1, rgba=[0.55, 0.55, 0.5, 1.0])
    return spec


def build_twin(terrain: Terrain, robot_xml: Path | None = None) -> mujoco.MjModel:
    return build_twin_spec(terrain, robot_xml).compile()
