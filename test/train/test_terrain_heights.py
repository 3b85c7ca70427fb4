"""Terrain height sampling: the cached height maps against Terrain.height_at; the scan grid."""
import numpy as np

from ascento_core.terrain import make_terrain
from ascento_train.env import SCAN_POINTS
from ascento_train.tiles import HeightMaps


def test_step_heights_exact_away_from_the_riser():
    step = make_terrain("step", 0, height_m=0.2, step_x_m=0.5)
    maps = HeightMaps([make_terrain("flat"), step], 0.02)
    rng = np.random.default_rng(0)
    x = rng.uniform(-3.5, 3.5, 500)
    y = rng.uniform(-3.5, 3.5, 500)
    keep = np.abs(x - 0.5) > 0.02
    got = maps.lookup(np.ones(1, dtype=int), x[keep][None], y[keep][None])[0]
    np.testing.assert_allclose(got, step.height_at(x[keep], y[keep]), atol=1e-6)
    assert np.all(maps.lookup(np.zeros(1, dtype=int), x[None], y[None]) == 0.0)


def test_slope_and_rough_pyramid_within_one_cell():
    slope = make_terrain("slope", 0, angle_deg=8.0)
    rough = make_terrain("rough_pyramid", 3, angle_deg=6.0, noise_m=0.05)
    maps = HeightMaps([slope, rough], 0.02)
    rng = np.random.default_rng(1)
    x = rng.uniform(-3.5, 3.5, (2, 400))
    y = rng.uniform(-3.5, 3.5, (2, 400))
    got = maps.lookup(np.array([0, 1]), x, y)
    # Nearest cell: error below one cell times the steepest local gradient.
    np.testing.assert_allclose(got[0], slope.height_at(x[0], y[0]), atol=0.02 * np.tan(np.radians(8)) + 1e-6)
    assert np.abs(got[1] - rough.height_at(x[1], y[1])).max() < 0.02 * (0.05 / 0.1) * 2 + 0.02 * 0.11
    # Off-tile points take the nearest edge cell, never garbage.
    edge = maps.lookup(np.array([0]), np.array([[10.0]]), np.array([[0.0]]))
    assert np.isfinite(edge).all()


def test_scan_grid_is_187_points_on_1_6_by_1_0_m():
    assert SCAN_POINTS.shape == (187, 2)
    assert np.ptp(SCAN_POINTS[:, 0]) == 1.6 and np.ptp(SCAN_POINTS[:, 1]) == 1.0
    assert len(np.unique(SCAN_POINTS[:, 0])) == 17 and len(np.unique(SCAN_POINTS[:, 1])) == 11
