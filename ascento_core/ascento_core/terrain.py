"""Terrain generation shared by the sim node and training (no MuJoCo import here).

A terrain is one square tile centred at the world origin, described as plain geometry in the
world frame: boxes (steps, stair columns, obstacles, the slope), one optional heightfield
(pyramids) and a ground plane at z = 0. The same description builds the MuJoCo model
(``ascento_core.twin.build_twin``) and answers height queries (``Terrain.height_at``) for the
critic's terrain scan and for spawn placement; ``height_at`` reproduces MuJoCo's own geometry
(box top faces, the heightfield's triangulation) so that both agree to float precision.

Steps and stairs ascend along +x. ``Terrain.info`` tells training and the sim where to spawn
and where the goal lies (see ``docs/terrain.md``). Every parameter is validated by
``make_terrain``; a ``TerrainError`` names the parameter and its allowed range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import numpy as np

from ascento_core.math3d import quat_from_axis_angle, quat_from_yaw, quat_multiply, quat_rotate


class TerrainError(ValueError):
    pass


@dataclass(frozen=True)
class Box:
    """A box resting in the world; rotation = yaw about z, then pitch about the box's y axis."""

    center: tuple[float, float, float]  # m, world
    half_size: tuple[float, float, float]  # m, box frame
    yaw_rad: float = 0.0
    pitch_rad: float = 0.0  # positive pitch tilts the box's +x end down (right-hand rule about y)

    def quat_wxyz(self) -> tuple[float, float, float, float]:
        """World-from-box orientation: yaw about z, then pitch about the box's y axis."""
        quat = quat_multiply(quat_from_yaw(self.yaw_rad),
                             quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), self.pitch_rad))
        return tuple(float(q) for q in quat)

    def rotation(self) -> np.ndarray:
        """World-from-box rotation matrix (columns = the box's axes in the world)."""
        return quat_rotate(np.array(self.quat_wxyz()), np.eye(3)).T

    def top_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Highest point of the box above (x, y), -inf where the box is not above the point.

        Exact for any rotation: the vertical line through (x, y) meets each of the box's three
        slabs |axis . (p - c)| <= half in a z interval; the box's top is the least upper bound,
        where the intervals overlap.
        """
        rot = self.rotation()
        dx, dy = x - self.center[0], y - self.center[1]
        z_high = np.full(np.shape(dx), np.inf)
        z_low = np.full(np.shape(dx), -np.inf)
        for axis, half in zip(rot.T, self.half_size):
            offset = axis[0] * dx + axis[1] * dy  # axis . (p - c) without the z part
            if abs(axis[2]) < 1e-12:  # a vertical face pair bounds x/y only
                z_high = np.where(np.abs(offset) <= half, z_high, -np.inf)
                continue
            a = (half - offset) / axis[2]
            b = (-half - offset) / axis[2]
            z_high = np.minimum(z_high, np.maximum(a, b))
            z_low = np.maximum(z_low, np.minimum(a, b))
        return np.where(z_low <= z_high, z_high, -np.inf) + self.center[2]


@dataclass(frozen=True)
class HeightField:
    """Regular grid of heights, row = y (row 0 at the lowest y), column = x (MuJoCo's layout).

    The surface between grid points is MuJoCo's: each cell split into two triangles along the
    diagonal from (row, col) to (row + 1, col + 1).
    """

    heights_m: np.ndarray  # (nrow, ncol) world heights of the grid vertices
    origin_xy: tuple[float, float]  # world position of the grid's centre
    size_xy: tuple[float, float]  # full extent in x and y, m

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height at (x, y), -inf outside the grid."""
        h = self.heights_m
        nrow, ncol = h.shape
        dx = self.size_xy[0] / (ncol - 1)
        dy = self.size_xy[1] / (nrow - 1)
        u = (x - (self.origin_xy[0] - self.size_xy[0] / 2)) / dx
        v = (y - (self.origin_xy[1] - self.size_xy[1] / 2)) / dy
        inside = (u >= 0) & (u <= ncol - 1) & (v >= 0) & (v <= nrow - 1)
        u = np.clip(u, 0, ncol - 1)
        v = np.clip(v, 0, nrow - 1)
        col = np.minimum(u.astype(np.intp), ncol - 2)  # truncation = floor for u >= 0
        row = np.minimum(v.astype(np.intp), nrow - 2)
        fu, fv = u - col, v - row
        flat = h.ravel()
        corner = row * ncol + col  # gathers from the flat grid: cheaper than 2-D indexing
        h00, h11 = flat[corner], flat[corner + (ncol + 1)]
        h01, h10 = flat[corner + 1], flat[corner + ncol]  # h01 = next column (x), h10 = next row
        lower = fu >= fv  # triangle (00, 01, 11) below the diagonal, (00, 10, 11) above
        z = np.where(lower,
                     h00 + fu * (h01 - h00) + fv * (h11 - h01),
                     h00 + fv * (h10 - h00) + fu * (h11 - h10))
        return np.where(inside, z, -np.inf)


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
        """Terrain surface height (m) at world points; vectorized over any broadcastable shape.

        The highest surface MuJoCo collides with above each point: ground plane (z = 0, when
        present), box top faces, heightfield. -inf where nothing is (no ground plane).
        """
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        x, y = np.broadcast_arrays(x, y)
        if np.isnan(x).any() or np.isnan(y).any():
            raise TerrainError(f"height_at: NaN in the query points ({np.isnan(x).sum()} x, "
                               f"{np.isnan(y).sum()} y)")
        height = np.full(x.shape, 0.0 if self.ground_plane else -np.inf)
        bounds, tilted = self._box_lookup
        inside = np.empty(x.shape, dtype=bool)
        scratch = np.empty(x.shape, dtype=bool)
        for x_low, x_high, y_low, y_high, top in bounds:
            # Upright, unrotated boxes (steps, stairs, obstacles): a bounds test, in place.
            np.greater_equal(x, x_low, out=inside)
            inside &= np.less_equal(x, x_high, out=scratch)
            inside &= np.greater_equal(y, y_low, out=scratch)
            inside &= np.less_equal(y, y_high, out=scratch)
            np.maximum(height, top, out=height, where=inside)
        for box in tilted:
            height = np.maximum(height, box.top_height(x, y))
        if self.heightfield is not None:
            height = np.maximum(height, self.heightfield.height(x, y))
        return height

    @cached_property
    def _box_lookup(self) -> tuple[list[tuple[float, float, float, float, float]], list[Box]]:
        bounds, tilted = [], []
        for box in self.boxes:
            if box.yaw_rad == 0.0 and box.pitch_rad == 0.0:
                (cx, cy, cz), (hx, hy, hz) = box.center, box.half_size
                bounds.append((cx - hx, cx + hx, cy - hy, cy + hy, cz + hz))
            else:
                tilted.append(box)
        return bounds, tilted

    def description(self) -> dict:
        """JSON-friendly summary (published as the sim's terrain ground truth)."""
        return _jsonable({"kind": self.kind, "params": self.params, "seed": self.seed,
                          "stairs": self.stairs, "extent_m": self.extent_m, **self.info})


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


# --- parameters ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Param:
    default: float | int
    low: float | int
    high: float | int
    help: str
    integer: bool = False


def _validate(kind: str, schema: dict[str, Param], params: dict) -> dict:
    unknown = sorted(set(params) - set(schema))
    if unknown:
        raise TerrainError(f"terrain '{kind}': unknown parameter '{unknown[0]}'; "
                           f"known: {sorted(schema)}")
    merged = {}
    for name, spec in schema.items():
        value = params.get(name, spec.default)
        what = "an integer" if spec.integer else "a number"
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise TerrainError(f"terrain '{kind}': parameter '{name}' must be {what} in "
                               f"[{spec.low}, {spec.high}], got {value!r}")
        if spec.integer and float(value) != int(value):
            raise TerrainError(f"terrain '{kind}': parameter '{name}' must be {what} in "
                               f"[{spec.low}, {spec.high}], got {value!r}")
        value = int(value) if spec.integer else float(value)
        if not (spec.low <= value <= spec.high):  # also rejects NaN
            raise TerrainError(f"terrain '{kind}': parameter '{name}' = {value} out of range "
                               f"[{spec.low}, {spec.high}] ({spec.help})")
        merged[name] = value
    return merged


# --- kinds -----------------------------------------------------------------------------------
# Every builder gets validated params, a seeded generator and the tile extent; returns the
# Terrain fields (boxes, heightfield, stairs, info).

EXTENT_M = 8.0
HALF_M = EXTENT_M / 2.0
MIN_PLATFORM_M = 1.0  # room on top of a step or flight: the goal and a stopping distance
# Paper ("Task"): spawn 0.3-1.0 m in front of the first riser, facing it.
STEP_SPAWN_DISTANCE_M = (0.3, 1.0)
# Paper: on the other terrains spawn in the middle, goal within a 1 m radius.
CENTRE_GOAL_RADIUS_M = 1.0
HFIELD_CELL_M = 0.1


def _centre_info(**extra) -> dict:
    return {"spawn_xy_m": (0.0, 0.0), "goal_radius_m": CENTRE_GOAL_RADIUS_M, **extra}


def _flat(p: dict, rng: np.random.Generator) -> dict:
    return {"info": _centre_info()}


def _climb_info(first_riser_x_m: float, last_riser_x_m: float, top_height_m: float) -> dict:
    return {
        "step_x_m": first_riser_x_m,
        "top_height_m": top_height_m,
        "platform_start_x_m": last_riser_x_m,
        "platform_center_x_m": (last_riser_x_m + HALF_M) / 2.0,
        "platform_length_m": HALF_M - last_riser_x_m,
        "spawn_distance_range_m": STEP_SPAWN_DISTANCE_M,
        "spawn_xy_m": (first_riser_x_m - sum(STEP_SPAWN_DISTANCE_M) / 2.0, 0.0),
        "climb_direction_xy": (1.0, 0.0),
    }


def _column(x_from: float, x_to: float, top_m: float) -> Box:
    """A full-width column from the ground up to top_m between x_from and x_to."""
    return Box(center=((x_from + x_to) / 2.0, 0.0, top_m / 2.0),
               half_size=((x_to - x_from) / 2.0, HALF_M, top_m / 2.0))


def _step(p: dict, rng: np.random.Generator) -> dict:
    x0, h = p["step_x_m"], p["height_m"]
    return {"boxes": (_column(x0, HALF_M, h),), "stairs": True,
            "info": _climb_info(x0, x0, h)}


def _stairs(p: dict, rng: np.random.Generator) -> dict:
    n, riser, tread, x0 = p["num_steps"], p["riser_m"], p["tread_m"], p["first_riser_x_m"]
    last = x0 + (n - 1) * tread
    if HALF_M - last < MIN_PLATFORM_M:
        raise TerrainError(
            f"terrain 'stairs': first_riser_x_m + (num_steps - 1) * tread_m = {last:.3f} m leaves "
            f"{HALF_M - last:.3f} m of top platform; needs >= {MIN_PLATFORM_M} m "
            f"(tile half extent {HALF_M} m): lower first_riser_x_m, num_steps or tread_m")
    risers = [x0 + k * tread for k in range(n)]
    boxes = tuple(_column(risers[k], risers[k + 1] if k + 1 < n else HALF_M, (k + 1) * riser)
                  for k in range(n))
    info = _climb_info(x0, last, n * riser)
    info["riser_x_m"] = tuple(risers)
    info["step_heights_m"] = tuple((k + 1) * riser for k in range(n))
    return {"boxes": boxes, "stairs": True, "info": info}


SLOPE_THICKNESS_M = 0.2
# The slope box's top face reaches this far past the tile's x edges, so that the incline covers
# the whole tile and the box's tilted end faces (3 cm wide in plan at 8.5 deg) lie outside it.
SLOPE_OVERHANG_M = 0.05


def _slope(p: dict, rng: np.random.Generator) -> dict:
    """One tilted box whose top face rises along +x from z = 0 at the tile's -x edge."""
    angle = math.radians(p["angle_deg"])
    if angle == 0.0:
        return {"info": _centre_info(angle_deg=0.0, centre_height_m=0.0)}
    half_length = (HALF_M + SLOPE_OVERHANG_M) / math.cos(angle)
    # Top face centre at (0, 0, HALF*tan); the box centre lies half a thickness below it.
    t = SLOPE_THICKNESS_M / 2.0
    top_centre_z = HALF_M * math.tan(angle)
    normal = (-math.sin(angle), 0.0, math.cos(angle))
    centre = (-t * normal[0], 0.0, top_centre_z - t * normal[2])
    box = Box(center=centre, half_size=(half_length, HALF_M, t), pitch_rad=-angle)
    return {"boxes": (box,), "info": _centre_info(angle_deg=p["angle_deg"],
                                                  centre_height_m=top_centre_z)}


def _pyramid_heights(angle_deg: float, top_width_m: float, cell_m: float) -> np.ndarray:
    n = int(round(EXTENT_M / cell_m)) + 1
    coords = np.linspace(-HALF_M, HALF_M, n)
    xx, yy = np.meshgrid(coords, coords)  # rows = y, columns = x
    distance_to_rim = HALF_M - np.maximum(np.abs(xx), np.abs(yy))
    top = (HALF_M - top_width_m / 2.0) * math.tan(math.radians(angle_deg))
    return np.minimum(distance_to_rim * math.tan(math.radians(angle_deg)), top)


def _pyramid_terrain(heights: np.ndarray, p: dict, extra: dict) -> dict:
    hf = HeightField(heights_m=_quantize_like_mujoco(heights), origin_xy=(0.0, 0.0),
                     size_xy=(EXTENT_M, EXTENT_M))
    top = (HALF_M - p["top_width_m"] / 2.0) * math.tan(math.radians(p["angle_deg"]))
    grid_cell_m = EXTENT_M / (heights.shape[1] - 1)  # cell_m rounded to fit the tile
    return {"heightfield": hf, "info": _centre_info(top_height_m=top, grid_cell_m=grid_cell_m,
                                                    **extra)}


def _quantize_like_mujoco(heights: np.ndarray) -> np.ndarray:
    """MuJoCo stores heightfields normalised to [0, 1] in float32; keep the same values here."""
    low, high = float(heights.min()), float(heights.max())
    span = high - low
    if span <= 0.0:
        return heights.astype(np.float64)
    normalised = ((heights - low) / span).astype(np.float32).astype(np.float64)
    return low + normalised * span


def _pyramid(p: dict, rng: np.random.Generator) -> dict:
    heights = _pyramid_heights(p["angle_deg"], p["top_width_m"], p["cell_m"])
    return _pyramid_terrain(heights, p, {})


def _rough_pyramid(p: dict, rng: np.random.Generator) -> dict:
    heights = _pyramid_heights(p["angle_deg"], p["top_width_m"], p["cell_m"])
    heights = heights + rng.uniform(0.0, p["noise_m"], size=heights.shape)
    return _pyramid_terrain(heights, p, {"noise_m": p["noise_m"]})


def _obstacles(p: dict, rng: np.random.Generator) -> dict:
    """Random axis-aligned boxes; a square around the spawn point stays clear."""
    if p["size_min_m"] > p["size_max_m"]:
        raise TerrainError(f"terrain 'obstacles': size_min_m = {p['size_min_m']} must be <= "
                           f"size_max_m = {p['size_max_m']}")
    clear = p["clear_half_width_m"]
    boxes = []
    if p["height_max_m"] > 0.0:
        attempts = 0
        while len(boxes) < p["num_obstacles"]:
            attempts += 1
            if attempts > 1000 * max(p["num_obstacles"], 1):
                raise TerrainError("terrain 'obstacles': could not place num_obstacles boxes "
                                   "outside the clear square; lower num_obstacles or "
                                   "clear_half_width_m")
            sx, sy = rng.uniform(p["size_min_m"], p["size_max_m"], size=2)
            cx = rng.uniform(-HALF_M + sx / 2, HALF_M - sx / 2)
            cy = rng.uniform(-HALF_M + sy / 2, HALF_M - sy / 2)
            height = rng.uniform(p["height_max_m"] / 2.0, p["height_max_m"])
            if abs(cx) < clear + sx / 2 and abs(cy) < clear + sy / 2:
                continue
            boxes.append(Box(center=(cx, cy, height / 2.0),
                             half_size=(sx / 2.0, sy / 2.0, height / 2.0)))
    return {"boxes": tuple(boxes), "info": _centre_info(height_max_m=p["height_max_m"])}


_PYRAMID_SCHEMA = {
    "angle_deg": Param(5.0, 0.0, 8.5, "side slope of the pyramid (paper: 0-8.5 deg)"),
    "top_width_m": Param(1.0, 0.5, 4.0, "side of the flat top around the spawn point"),
    "cell_m": Param(HFIELD_CELL_M, 0.05, 0.2, "heightfield grid spacing (noise wavelength)"),
}

_KINDS: dict[str, tuple[Callable[[dict, np.random.Generator], dict], dict[str, Param]]] = {
    "flat": (_flat, {}),
    "step": (_step, {
        "height_m": Param(0.14, 0.05, 0.30, "riser height of the single step"),
        "step_x_m": Param(0.0, -2.0, 2.0, "x of the riser; room before and after >= 2 m"),
    }),
    "stairs": (_stairs, {
        "num_steps": Param(5, 1, 10, "number of risers in the flight", integer=True),
        "riser_m": Param(0.12, 0.03, 0.20, "height of each riser"),
        "tread_m": Param(0.5, 0.25, 1.0, "depth of each tread; >= 0.25 m fits a 0.2 m wheel"),
        "first_riser_x_m": Param(-1.0, -3.0, 2.0, "x of the first riser"),
    }),
    "slope": (_slope, {
        "angle_deg": Param(5.0, 0.0, 8.5, "incline rising along +x (paper: 0-8.5 deg)"),
    }),
    "pyramid": (_pyramid, dict(_PYRAMID_SCHEMA)),
    "rough_pyramid": (_rough_pyramid, {
        **_PYRAMID_SCHEMA,
        "noise_m": Param(0.03, 0.0, 0.05, "uniform height noise per grid point (paper: <= 5 cm)"),
    }),
    "obstacles": (_obstacles, {
        "height_max_m": Param(0.06, 0.0, 0.10, "tallest obstacle; heights uniform in [max/2, max]"),
        "size_min_m": Param(1.0, 1.0, 2.0, "smallest obstacle side (paper: 1-2 m)"),
        "size_max_m": Param(2.0, 1.0, 2.0, "largest obstacle side (paper: 1-2 m)"),
        "num_obstacles": Param(16, 0, 40, "number of boxes on the tile", integer=True),
        "clear_half_width_m": Param(0.5, 0.0, 1.5, "half side of the obstacle-free spawn square"),
    }),
}
KINDS = tuple(_KINDS)


def terrain_parameters(kind: str) -> dict[str, Param]:
    """The parameter schema of a kind (defaults, ranges, help)."""
    if kind not in _KINDS:
        raise TerrainError(f"terrain kind '{kind}' unknown; known: {list(KINDS)}")
    return dict(_KINDS[kind][1])


def make_terrain(kind: str, seed: int = 0, **params) -> Terrain:
    if kind not in _KINDS:
        raise TerrainError(f"terrain kind '{kind}' unknown; known: {list(KINDS)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise TerrainError(f"terrain '{kind}': seed must be a non-negative integer, got {seed!r}")
    builder, schema = _KINDS[kind]
    merged = _validate(kind, schema, params)
    built = builder(merged, np.random.default_rng(int(seed)))
    return Terrain(kind=kind, params=merged, seed=int(seed), extent_m=EXTENT_M, **built)


# --- curriculum ------------------------------------------------------------------------------
# Paper ("Terrains and curriculum"): 6 columns x 12 rows of rising difficulty. The stairs
# columns hold one step in the first half of the rows and flights of five in the second half.

CURRICULUM_COLUMNS = ("stairs", "stairs", "slope", "obstacles", "pyramid", "rough_pyramid")
CURRICULUM_NUM_LEVELS = 12
STEP_HEIGHT_RAMP_M = (0.05, 0.30)
STAIRS_RISER_RAMP_M = (0.05, 0.20)
STAIRS_NUM_STEPS = 5
ANGLE_RAMP_DEG = (0.0, 8.5)
ROUGH_NOISE_RAMP_M = (0.0, 0.05)
OBSTACLE_HEIGHT_RAMP_M = (0.0, 0.10)


def _ramp(bounds: tuple[float, float], index: int, count: int) -> float:
    fraction = index / (count - 1) if count > 1 else 1.0
    value = bounds[0] * (1.0 - fraction) + bounds[1] * fraction
    return min(max(value, min(bounds)), max(bounds))  # no rounding past the validated range


def terrain_for_level(column_kind: str, level: int, num_levels: int = CURRICULUM_NUM_LEVELS,
                      seed: int = 0, single_step_rows: int | None = None) -> Terrain:
    """The terrain of one curriculum cell; level 0 is the easiest row.

    On a stairs column the first ``single_step_rows`` rows (default: half, the paper's split)
    are one step of rising height, the remaining rows flights of steps. More single-step rows
    make the height increments between rows smaller."""
    if column_kind not in set(CURRICULUM_COLUMNS):
        raise TerrainError(f"curriculum column '{column_kind}' unknown; "
                           f"known: {sorted(set(CURRICULUM_COLUMNS))}")
    if isinstance(num_levels, bool) or not isinstance(num_levels, (int, np.integer)) \
            or num_levels < 2:
        raise TerrainError(f"num_levels must be an integer >= 2, got {num_levels!r}")
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) \
            or not 0 <= level < num_levels:
        raise TerrainError(f"level must be an integer in [0, {num_levels - 1}], got {level!r}")
    level, num_levels = int(level), int(num_levels)
    if column_kind == "stairs":
        single_rows = num_levels // 2 if single_step_rows is None else single_step_rows
        if isinstance(single_rows, bool) or not isinstance(single_rows, (int, np.integer)) \
                or not 1 <= single_rows <= num_levels:
            raise TerrainError(f"single_step_rows must be an integer in [1, {num_levels}], "
                               f"got {single_step_rows!r}")
        single_rows = int(single_rows)
        if level < single_rows:
            return make_terrain("step", seed,
                                height_m=_ramp(STEP_HEIGHT_RAMP_M, level, single_rows))
        return make_terrain("stairs", seed, num_steps=STAIRS_NUM_STEPS,
                            riser_m=_ramp(STAIRS_RISER_RAMP_M, level - single_rows,
                                          num_levels - single_rows))
    angle = _ramp(ANGLE_RAMP_DEG, level, num_levels)
    if column_kind == "slope":
        return make_terrain("slope", seed, angle_deg=angle)
    if column_kind == "pyramid":
        return make_terrain("pyramid", seed, angle_deg=angle)
    if column_kind == "rough_pyramid":
        return make_terrain("rough_pyramid", seed, angle_deg=angle,
                            noise_m=_ramp(ROUGH_NOISE_RAMP_M, level, num_levels))
    return make_terrain("obstacles", seed,
                        height_max_m=_ramp(OBSTACLE_HEIGHT_RAMP_M, level, num_levels))


def support_height_m(height_at: Callable[[np.ndarray, np.ndarray], np.ndarray],
                     x_m: np.ndarray, y_m: np.ndarray, yaw_rad: np.ndarray,
                     reach_m: float) -> np.ndarray:
    """Height of the ground a base at (x, y) stands over: the lowest terrain at the point and at
    ``reach_m`` ahead, behind, left and right of it in the heading (yaw) frame; shape of ``x_m``.

    Why not the terrain straight under the base origin: a robot crossing a step edge at its
    normal ride height has its wheels still on the lower floor while its base origin is
    already over the top, so "height above the terrain under the base" drops by the step's
    height for a moment (a 22 cm step and a 0.36 m ride height read 0.14 m) and a low-base
    check calls that a fall. Over flat ground, slopes and pyramids this differs from the point
    value by at most ``reach_m`` times the slope. ``reach_m`` 0 is the point value.

    ``height_at(x, y)`` takes broadcastable arrays (``Terrain.height_at``, or training's batched
    height-grid lookup with the env index bound).
    """
    if reach_m < 0.0:
        raise TerrainError(f"reach_m must be >= 0, got {reach_m!r}")
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    if reach_m == 0.0:
        return np.asarray(height_at(x, y), dtype=np.float64)
    yaw = np.asarray(yaw_rad, dtype=np.float64)
    c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    # The point itself, then +-reach along the heading's x and y axes.
    ahead = np.array([0.0, 1.0, -1.0, 0.0, 0.0]) * reach_m
    left = np.array([0.0, 0.0, 0.0, 1.0, -1.0]) * reach_m
    px = x[..., None] + c * ahead - s * left
    py = y[..., None] + s * ahead + c * left
    return np.asarray(height_at(px, py), dtype=np.float64).min(axis=-1)
