"""Terrain generation: parameter validation, heights against MuJoCo ray casts, geometry, ramp."""
from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from ascento_core.terrain import (
    CURRICULUM_COLUMNS, KINDS, STAIRS_NUM_STEPS, Box, HeightField, Terrain, TerrainError,
    make_terrain,
    terrain_for_level, terrain_parameters,
)
from ascento_core.twin import build_twin, terrain_geom_names

# Non-default parameters per kind so that every code path shows in the ray-cast comparison.
HARD_PARAMS = {
    "flat": {},
    "step": {"height_m": 0.3, "step_x_m": 0.7},
    "stairs": {"riser_m": 0.2, "tread_m": 0.3, "first_riser_x_m": -0.5},
    "slope": {"angle_deg": 8.5},
    "pyramid": {"angle_deg": 8.5, "top_width_m": 1.0},
    "rough_pyramid": {"angle_deg": 6.0, "noise_m": 0.05},
    "obstacles": {"height_max_m": 0.1, "num_obstacles": 25},
}


def ray_heights(terrain, xs, ys):
    """Heights MuJoCo sees: straight-down rays onto the twin's terrain, robot moved away."""
    model = build_twin(terrain)
    data = mujoco.MjData(model)
    data.qpos[:3] = (100.0, 100.0, 100.0)  # the robot far above the tile
    mujoco.mj_forward(model, data)
    geom_id = np.zeros(1, np.int32)
    top = 10.0
    out = np.empty(len(xs))
    for i, (x, y) in enumerate(zip(xs, ys)):
        distance = mujoco.mj_ray(model, data, np.array([x, y, top]), np.array([0.0, 0.0, -1.0]),
                                 None, 1, -1, geom_id)
        assert distance >= 0, f"ray at ({x}, {y}) hit nothing"
        assert model.geom(int(geom_id[0])).name in terrain_geom_names(model)
        out[i] = top - distance
    return out


@pytest.mark.parametrize("kind", KINDS)
def test_height_at_equals_mujoco_ray_casts(kind):
    terrain = make_terrain(kind, seed=7, **HARD_PARAMS[kind])
    rng = np.random.default_rng(1)
    lim = terrain.extent_m / 2
    xs, ys = rng.uniform(-lim, lim, 400), rng.uniform(-lim, lim, 400)
    if terrain.boxes and terrain.kind != "slope":  # and right beside a vertical edge
        box = terrain.boxes[len(terrain.boxes) // 2]
        edge = box.center[0] - box.half_size[0]
        xs = np.concatenate([xs, np.full(20, edge - 1e-4), np.full(20, edge + 1e-4)])
        ys = np.concatenate([ys, rng.uniform(-1, 1, 40)])
    expected = ray_heights(terrain, xs, ys)
    np.testing.assert_allclose(terrain.height_at(xs, ys), expected, atol=1e-6)


def test_rotated_boxes_match_mujoco():
    # Yaw and pitch together: the same rotation reaches MuJoCo (quat) and height_at (matrix).
    boxes = (Box(center=(0.5, -0.3, 0.1), half_size=(0.8, 0.4, 0.15), yaw_rad=0.7,
                 pitch_rad=-0.12),
             Box(center=(-1.0, 1.0, 0.05), half_size=(0.5, 0.3, 0.05), yaw_rad=-2.0))
    terrain = Terrain(kind="test", params={}, seed=0, boxes=boxes)
    rng = np.random.default_rng(3)
    xs, ys = rng.uniform(-2.0, 2.0, 3000), rng.uniform(-2.0, 2.0, 3000)
    expected = ray_heights(terrain, xs, ys)
    np.testing.assert_allclose(terrain.height_at(xs, ys), expected, atol=1e-6)
    # 3000 points put about ten on the pitched box's end face, visible from above.


def test_height_at_is_vectorized_over_any_shape():
    terrain = make_terrain("rough_pyramid", seed=2)
    x = np.linspace(-1, 1, 17)[:, None]
    y = np.linspace(-0.5, 0.5, 11)[None, :]
    grid = terrain.height_at(x, y)
    assert grid.shape == (17, 11)
    assert grid[3, 4] == terrain.height_at(x[3, 0], y[0, 4])
    assert terrain.height_at(0.0, 0.0).shape == ()
    with pytest.raises(TerrainError, match="NaN"):
        terrain.height_at(np.array([0.0, np.nan]), 0.0)
    # Outside the tile only the ground plane is left.
    assert terrain.height_at(100.0, -100.0) == 0.0


def test_heightfield_triangulation_matches_mujoco_split():
    # One raised vertex: the diagonal from (row, col) to (row+1, col+1) decides the surface.
    heights = np.zeros((2, 2))
    heights[1, 0] = 1.0  # row 1 (high y), column 0 (low x)
    hf = HeightField(heights_m=heights, origin_xy=(0.0, 0.0), size_xy=(2.0, 2.0))
    # Above the diagonal (v > u): triangle (00, 10, 11) carries the raised vertex.
    assert hf.height(np.array(-0.5), np.array(0.5)) == pytest.approx(0.5)
    # Below it: triangle (00, 01, 11), flat.
    assert hf.height(np.array(0.5), np.array(-0.5)) == pytest.approx(0.0)
    assert hf.height(np.array(1.5), np.array(0.0)) == -np.inf


def test_pitched_box_top_face():
    box = Box(center=(0.0, 0.0, 0.0), half_size=(1.0, 1.0, 0.1), pitch_rad=-0.1)
    # Top face rises along +x: normal (-sin, 0, cos) through the face centre.
    z = box.top_height(np.array([0.0, 0.5]), np.array([0.0, 0.0]))
    assert z[0] == pytest.approx(0.1 / math.cos(0.1))
    assert z[1] - z[0] == pytest.approx(0.5 * math.tan(0.1))


# --- parameters ---

def test_unknown_kind_lists_known_kinds():
    with pytest.raises(TerrainError, match="'stair'.*known:.*'stairs'"):
        make_terrain("stair")


def test_unknown_parameter_is_named():
    with pytest.raises(TerrainError, match="unknown parameter 'height'.*height_m"):
        make_terrain("step", height=0.1)


@pytest.mark.parametrize("kind, name, value, fragment", [
    ("step", "height_m", 0.31, r"\[0.05, 0.3\]"),
    ("step", "height_m", 0.04, r"\[0.05, 0.3\]"),
    ("step", "height_m", float("nan"), r"\[0.05, 0.3\]"),
    ("step", "step_x_m", "1", r"must be a number"),
    ("step", "height_m", True, r"must be a number"),
    ("stairs", "num_steps", 2.5, r"must be an integer"),
    ("stairs", "num_steps", 0, r"\[1, 10\]"),
    ("stairs", "riser_m", 0.25, r"\[0.03, 0.2\]"),
    ("stairs", "tread_m", 0.2, r"\[0.25, 1.0\]"),
    ("slope", "angle_deg", 9.0, r"\[0.0, 8.5\]"),
    ("slope", "angle_deg", -1.0, r"\[0.0, 8.5\]"),
    ("pyramid", "angle_deg", 8.6, r"\[0.0, 8.5\]"),
    ("rough_pyramid", "noise_m", 0.06, r"\[0.0, 0.05\]"),
    ("obstacles", "height_max_m", 0.11, r"\[0.0, 0.1\]"),
    ("obstacles", "size_min_m", 0.5, r"\[1.0, 2.0\]"),
    ("obstacles", "size_max_m", 2.5, r"\[1.0, 2.0\]"),
])
def test_bad_parameter_error_names_parameter_and_range(kind, name, value, fragment):
    with pytest.raises(TerrainError) as error:
        make_terrain(kind, **{name: value})
    assert f"'{kind}'" in str(error.value)
    assert name in str(error.value)
    assert error.match(fragment)


def test_cross_parameter_checks_name_the_parameters():
    with pytest.raises(TerrainError, match="first_riser_x_m.*num_steps.*tread_m"):
        make_terrain("stairs", num_steps=10, tread_m=1.0, first_riser_x_m=0.0)
    with pytest.raises(TerrainError, match="size_min_m.*size_max_m"):
        make_terrain("obstacles", size_min_m=1.8, size_max_m=1.2)


def test_bad_seed_is_refused():
    with pytest.raises(TerrainError, match="seed"):
        make_terrain("flat", seed=-1)


@pytest.mark.parametrize("kind", KINDS)
def test_defaults_are_inside_their_ranges_and_recorded(kind):
    terrain = make_terrain(kind)
    schema = terrain_parameters(kind)
    assert set(terrain.params) == set(schema)
    for name, spec in schema.items():
        assert spec.low <= spec.default <= spec.high, name
        assert terrain.params[name] == spec.default
    json.dumps(terrain.description())  # JSON-friendly for the sim's ground-truth topic


# --- geometry ---

def test_step_has_one_riser_with_room_before_and_after():
    terrain = make_terrain("step", height_m=0.14, step_x_m=0.0)
    assert terrain.stairs
    x = np.array([-3.9, -0.01, 0.01, 3.9])
    np.testing.assert_allclose(terrain.height_at(x, np.zeros(4)), [0, 0, 0.14, 0.14])
    assert terrain.info["step_x_m"] == 0.0
    assert terrain.info["top_height_m"] == pytest.approx(0.14)
    assert terrain.info["platform_center_x_m"] == pytest.approx(2.0)
    spawn_x = terrain.info["spawn_xy_m"][0]
    low, high = terrain.info["spawn_distance_range_m"]
    assert low <= terrain.info["step_x_m"] - spawn_x <= high


def test_stairs_have_five_risers_of_equal_height():
    riser, tread, x0 = 0.12, 0.4, -1.0
    terrain = make_terrain("stairs", riser_m=riser, tread_m=tread, first_riser_x_m=x0)
    assert terrain.stairs
    assert len(terrain.info["riser_x_m"]) == 5
    # Sample a profile along x and count the jumps.
    x = np.linspace(-3.5, 3.5, 7001)
    profile = terrain.height_at(x, np.zeros_like(x))
    jumps = np.diff(profile)
    risers = np.flatnonzero(np.abs(jumps) > 1e-9)
    assert len(risers) == 5
    np.testing.assert_allclose(jumps[risers], riser)
    np.testing.assert_allclose(x[risers], x0 + tread * np.arange(5), atol=2e-3)
    assert terrain.info["top_height_m"] == pytest.approx(5 * riser)
    assert terrain.info["platform_start_x_m"] == pytest.approx(x0 + 4 * tread)
    # Flat treads: constant height between risers.
    mid_treads = x0 + tread * (np.arange(4) + 0.5)
    np.testing.assert_allclose(terrain.height_at(mid_treads, 0.3 * np.ones(4)),
                               riser * np.arange(1, 5))


@pytest.mark.parametrize("angle_deg", [0.0, 3.0, 8.5])
def test_slope_angle(angle_deg):
    terrain = make_terrain("slope", angle_deg=angle_deg)
    x = np.linspace(-3.5, 3.5, 50)
    z = terrain.height_at(x, np.full_like(x, 1.3))
    gradient = np.diff(z) / np.diff(x)
    np.testing.assert_allclose(gradient, math.tan(math.radians(angle_deg)), atol=1e-9)
    assert z.min() >= 0.0  # nothing below the ground plane
    assert terrain.info["centre_height_m"] == pytest.approx(terrain.height_at(0.0, 0.0))


@pytest.mark.parametrize("kind", ["pyramid", "rough_pyramid"])
def test_pyramid_slope_and_flat_top(kind):
    params = {"angle_deg": 8.5, "top_width_m": 1.0}
    if kind == "rough_pyramid":
        params["noise_m"] = 0.0  # the smooth shape underneath
    terrain = make_terrain(kind, seed=3, **params)
    top = terrain.info["top_height_m"]
    assert top == pytest.approx((4.0 - 0.5) * math.tan(math.radians(8.5)))
    # Flat top on the centre square, slope down towards every side.
    np.testing.assert_allclose(terrain.height_at([0.0, 0.45, -0.45], [0.0, -0.45, 0.3]), top)
    x = np.linspace(1.0, 3.5, 26)  # along a grid row: exact piecewise-linear profile
    for dx, dy in [(1, 0), (-1, 0), (0, 1), (0, -1)]:
        z = terrain.height_at(dx * x, dy * x)
        np.testing.assert_allclose(np.diff(z) / np.diff(x), -math.tan(math.radians(8.5)),
                                   atol=1e-6)
    # Everywhere: the ideal pyramid, except where MuJoCo's cell diagonal cuts the x = -y crest.
    g = np.linspace(-3.99, 3.99, 401)
    xx, yy = np.meshgrid(g, g)
    tan = math.tan(math.radians(8.5))
    ideal = np.minimum((4.0 - np.maximum(np.abs(xx), np.abs(yy))) * tan, top)
    deviation = terrain.height_at(xx, yy) - ideal
    assert deviation.max() < 1e-6
    assert deviation.min() > -terrain.info["grid_cell_m"] * tan / 2 - 1e-6


def test_rough_pyramid_noise_is_bounded_and_present():
    noise = 0.05
    rough = make_terrain("rough_pyramid", seed=4, noise_m=noise)
    smooth = make_terrain("pyramid", angle_deg=rough.params["angle_deg"])
    deviation = rough.heightfield.heights_m - smooth.heightfield.heights_m
    assert deviation.min() >= -1e-6 and deviation.max() <= noise + 1e-6
    assert deviation.max() > 0.9 * noise and deviation.std() > 0.25 * noise
    zero = make_terrain("rough_pyramid", seed=4, noise_m=0.0)
    np.testing.assert_allclose(zero.heightfield.heights_m, smooth.heightfield.heights_m, atol=1e-6)


def test_obstacle_heights_and_sizes_in_range_spawn_clear():
    terrain = make_terrain("obstacles", seed=5, height_max_m=0.1, num_obstacles=30,
                           clear_half_width_m=0.5)
    assert len(terrain.boxes) == 30
    heights = np.array([2 * b.half_size[2] for b in terrain.boxes])
    sides = np.array([2 * np.array(b.half_size[:2]) for b in terrain.boxes])
    assert heights.min() >= 0.05 - 1e-12 and heights.max() <= 0.1 + 1e-12
    assert sides.min() >= 1.0 and sides.max() <= 2.0
    for box in terrain.boxes:  # bottom on the ground, inside the tile
        assert box.center[2] - box.half_size[2] == pytest.approx(0.0)
        assert abs(box.center[0]) + box.half_size[0] <= 4.0 + 1e-12
        assert abs(box.center[1]) + box.half_size[1] <= 4.0 + 1e-12
    g = np.linspace(-0.5, 0.5, 21)
    assert np.all(terrain.height_at(g[:, None], g[None, :]) == 0.0)
    assert not make_terrain("obstacles", height_max_m=0.0).boxes


@pytest.mark.parametrize("kind", KINDS)
def test_same_seed_same_terrain_other_seed_differs(kind):
    first, again = make_terrain(kind, seed=11), make_terrain(kind, seed=11)
    other = make_terrain(kind, seed=12)
    points = np.random.default_rng(0).uniform(-3.9, 3.9, (2, 500))
    np.testing.assert_array_equal(first.height_at(*points), again.height_at(*points))
    assert first.description() == again.description()
    randomised = kind in ("rough_pyramid", "obstacles")
    assert (not np.array_equal(first.height_at(*points), other.height_at(*points))) == randomised


# --- curriculum ---

def test_curriculum_columns():
    assert CURRICULUM_COLUMNS == ("stairs", "stairs", "slope", "obstacles", "pyramid",
                                  "rough_pyramid")
    for column in set(CURRICULUM_COLUMNS):
        assert terrain_for_level(column, 0, 12, seed=0).stairs == (column == "stairs")


def test_curriculum_stairs_column_single_steps_then_flights():
    cells = [terrain_for_level("stairs", level, 12, seed=1) for level in range(12)]
    assert [t.kind for t in cells] == ["step"] * 6 + ["stairs"] * 6
    step_heights = [t.params["height_m"] for t in cells[:6]]
    np.testing.assert_allclose(step_heights, np.linspace(0.05, 0.30, 6))
    risers = [t.params["riser_m"] for t in cells[6:]]
    assert np.all(np.diff(risers) > 0)
    assert all(t.params["num_steps"] == STAIRS_NUM_STEPS == 5 for t in cells[6:])


def test_curriculum_stairs_column_with_more_single_step_rows_has_finer_heights():
    cells = [terrain_for_level("stairs", level, 12, seed=1, single_step_rows=8)
             for level in range(12)]
    assert [t.kind for t in cells] == ["step"] * 8 + ["stairs"] * 4
    step_heights = [t.params["height_m"] for t in cells[:8]]
    np.testing.assert_allclose(step_heights, np.linspace(0.05, 0.30, 8))
    assert np.max(np.diff(step_heights)) < 0.05 - 1e-9
    risers = [t.params["riser_m"] for t in cells[8:]]
    assert np.all(np.diff(risers) > 0)
    for bad in (0, 13, 2.5, True):
        with pytest.raises(TerrainError, match="single_step_rows"):
            terrain_for_level("stairs", 0, 12, single_step_rows=bad)


@pytest.mark.parametrize("column, key, last", [
    ("slope", "angle_deg", 8.5), ("pyramid", "angle_deg", 8.5),
    ("rough_pyramid", "angle_deg", 8.5), ("rough_pyramid", "noise_m", 0.05),
    ("obstacles", "height_max_m", 0.10),
])
def test_curriculum_ramp_monotonic(column, key, last):
    values = [terrain_for_level(column, level, 12, seed=2).params[key] for level in range(12)]
    assert values[0] == 0.0
    assert values[-1] == pytest.approx(last)
    assert np.all(np.diff(values) > 0)


def test_curriculum_rejects_bad_cells():
    with pytest.raises(TerrainError, match="column 'stair'"):
        terrain_for_level("stair", 0, 12)
    with pytest.raises(TerrainError, match=r"level.*\[0, 11\]"):
        terrain_for_level("slope", 12, 12)
    with pytest.raises(TerrainError, match="num_levels"):
        terrain_for_level("slope", 0, 1)
