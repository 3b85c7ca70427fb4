"""Terrain generation shared by the sim node and training (no MuJoCo import here).

A terrain is described as plain geometry (boxes, one optional heightfield, a ground plane) in
the world frame, so that the same description builds the MuJoCo model (``ascento_core.twin``)
and answers height queries (``Terrain.height_at``) for the critic's terrain scan and for spawn
placement.

Kinds and parameters are validated by ``make_terrain``; errors name the parameter.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class TerrainError(ValueError):
    pass


@dataclass(frozen=True)
class Box:
    center: tuple[float, float, float]  # m, world
    half_size: tuple[float, float, float]  # m
    yaw_rad: float = 0.0


@dataclass(frozen=True)
class HeightField:
    heights_m: np.ndarray  # (ny, nx) heights of a regular grid, row = y, column = x
    origin_xy: tuple[float, float]  # world position of the grid's centre
    size_xy: tuple[float, float]  # full extent in x and y, m


@dataclass(frozen=True)
class Terrain:
    kind: str
    params: dict
    seed: int
    boxes: tuple[Box, ...] = ()
    heightfield: HeightField | None = None
    ground_plane: bool = True
    stairs: bool = False  # the terrain boolean ("stair mode") is 1 on these
    extent_m: float = 8.0  # square tile side, centred on the origin
    info: dict = field(default_factory=dict)

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Terrain surface height (m) at world points; vectorized over any shape."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        height = np.zeros(np.broadcast(x, y).shape)
        for box in self.boxes:
            c, s = np.cos(-box.yaw_rad), np.sin(-box.yaw_rad)
            dx, dy = x - box.center[0], y - box.center[1]
            lx, ly = c * dx - s * dy, s * dx + c * dy
            inside = (np.abs(lx) <= box.half_size[0]) & (np.abs(ly) <= box.half_size[1])
            height = np.where(inside, np.maximum(height, box.center[2] + box.half_size[2]), height)
        return height

    def description(self) -> dict:
        """JSON-friendly summary (published as the sim's terrain ground truth)."""
        return {"kind": self.kind, "params": self.params, "seed": self.seed,
                "stairs": self.stairs, "extent_m": self.extent_m, **self.info}


def _flat(params: dict, rng: np.random.Generator) -> dict:
    return {}


_BUILDERS = {"flat": (_flat, {})}
KINDS = tuple(_BUILDERS)


def make_terrain(kind: str, seed: int = 0, **params) -> Terrain:
    if kind not in _BUILDERS:
        raise TerrainError(f"terrain kind '{kind}' unknown; known: {list(KINDS)}")
    builder, defaults = _BUILDERS[kind]
    unknown = sorted(set(params) - set(defaults))
    if unknown:
        raise TerrainError(f"terrain '{kind}': unknown parameter '{unknown[0]}'; "
                           f"known: {sorted(defaults)}")
    merged = {**defaults, **params}
    built = builder(merged, np.random.default_rng(seed))
    return Terrain(kind=kind, params=merged, seed=seed, **built)
