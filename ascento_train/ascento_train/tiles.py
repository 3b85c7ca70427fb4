"""The curriculum grid: one terrain tile per (column, level), its MuJoCo model and height map.

Terrains come from ``ascento_core.terrain`` (the generator the sim node uses too); this module
only caches what training needs per tile: the padded training model and a regular height grid
for batched lookups (critic scan, base height above ground).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ascento_core import terrain as terrain_module
from ascento_core.terrain import Terrain

from ascento_train.physics import build_training_spec


def known_terrain_kinds() -> set[str]:
    """Column kinds a curriculum may use: the terrain module's curriculum columns and 'flat'."""
    return set(getattr(terrain_module, "CURRICULUM_COLUMNS", ())) | {"flat"}


def tile_terrain(kind: str, level: int, num_levels: int, seed: int,
                 stairs_single_step_rows: int = 0) -> Terrain:
    """``stairs_single_step_rows`` 0 = the terrain module's default split (half the rows)."""
    if kind == "flat":
        return terrain_module.make_terrain("flat", seed)
    return terrain_module.terrain_for_level(kind, level, max(num_levels, 2), seed,
                                            single_step_rows=stairs_single_step_rows or None)


@dataclass
class Tile:
    column: int
    level: int
    kind: str
    terrain: Terrain
    stairs: bool


class HeightMaps:
    """Stacked height grids of all tiles; nearest-cell lookup, batched over envs and points."""

    def __init__(self, terrains: list[Terrain], resolution_m: float):
        extent = max(t.extent_m for t in terrains)
        self.resolution_m = float(resolution_m)
        self.half_extent_m = extent / 2.0
        self.cells = int(round(extent / resolution_m)) + 1
        coords = np.linspace(-self.half_extent_m, self.half_extent_m, self.cells)
        self.coords = coords
        xx, yy = np.meshgrid(coords, coords, indexing="xy")  # [row = y, col = x]
        grids = []
        for t in terrains:
            h = t.height_at(xx, yy)
            grids.append(np.where(np.isfinite(h), h, -10.0).astype(np.float32))
        self.grids = np.stack(grids)  # (tiles, cells, cells)
        self.step = coords[1] - coords[0]

    def lookup(self, tile_index: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Heights at world points; ``tile_index`` (N,), ``x``/``y`` (N, ...). Off-tile points
        take the nearest edge cell."""
        col = np.rint((np.asarray(x) + self.half_extent_m) / self.step).astype(np.intp)
        row = np.rint((np.asarray(y) + self.half_extent_m) / self.step).astype(np.intp)
        np.clip(col, 0, self.cells - 1, out=col)
        np.clip(row, 0, self.cells - 1, out=row)
        tiles = np.asarray(tile_index, dtype=np.intp).reshape((-1,) + (1,) * (col.ndim - 1))
        return self.grids[tiles, row, col].astype(np.float64)


class TileGrid:
    """All curriculum cells: ``index(column, level)`` -> tile, model and height grid."""

    def __init__(self, columns: list[str], num_levels: int, stairs_kinds: list[str], seed: int,
                 height_resolution_m: float, stairs_single_step_rows: int = 0):
        self.columns = list(columns)
        self.num_columns = len(columns)
        self.num_levels = int(num_levels)
        self.tiles: list[Tile] = []
        for c, kind in enumerate(columns):
            for level in range(num_levels):
                terrain = tile_terrain(kind, level, num_levels, seed * 1000 + c * 100 + level,
                                       stairs_single_step_rows)
                stairs = bool(terrain.stairs) or kind in stairs_kinds
                self.tiles.append(Tile(c, level, kind, terrain, stairs))
        self.models = [build_training_spec(t.terrain).compile() for t in self.tiles]
        self.heights = HeightMaps([t.terrain for t in self.tiles], height_resolution_m)
        self.stairs = np.array([t.stairs for t in self.tiles])
        self.half_extent_m = self.heights.half_extent_m

    def index(self, column: np.ndarray, level: np.ndarray) -> np.ndarray:
        return np.asarray(column) * self.num_levels + np.asarray(level)
