"""support_height_m: the ground a base stands over, for the low-base fall check (training's
terminations, the evaluation protocol)."""
import math

import numpy as np
import pytest

from ascento_core.terrain import TerrainError, make_terrain, support_height_m


def test_a_base_crossing_a_step_edge_stands_over_the_lower_floor():
    step = make_terrain("step", seed=0, height_m=0.22, step_x_m=0.0)
    # Base origins just past the riser (the failures the point check called "low"), facing +x.
    x = np.array([0.01, 0.1, 0.2])
    y = np.zeros(3)
    yaw = np.zeros(3)
    np.testing.assert_allclose(support_height_m(step.height_at, x, y, yaw, 0.0), 0.22)
    np.testing.assert_allclose(support_height_m(step.height_at, x, y, yaw, 0.25), 0.0)
    # Far past the edge the reach is on the top as well: the robot stands on the step.
    np.testing.assert_allclose(support_height_m(step.height_at, np.array([0.5]), np.zeros(1),
                                                np.zeros(1), 0.25), 0.22)


def test_the_reach_turns_with_the_heading():
    step = make_terrain("step", seed=0, height_m=0.22, step_x_m=0.0)
    # At x = 0.1 facing +y the points ahead and behind stay on the top; the one on the left
    # (-x) is on the floor with a reach of 0.25 and still on the top with 0.05.
    at = (np.array([0.1]), np.zeros(1), np.array([math.pi / 2]))
    assert support_height_m(step.height_at, *at, 0.25)[0] == pytest.approx(0.0)
    assert support_height_m(step.height_at, *at, 0.05)[0] == pytest.approx(0.22)
    # Diagonal crossing: the point behind, rotated by 45 deg, is on the floor.
    diag = (np.array([0.1]), np.array([0.0]), np.array([math.pi / 4]))
    assert support_height_m(step.height_at, *diag, 0.25)[0] == pytest.approx(0.0)


def test_on_a_slope_the_reach_lowers_the_support_by_at_most_reach_times_the_slope():
    slope = make_terrain("slope", seed=0, angle_deg=8.5)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-1.0, 1.0, 50), rng.uniform(-1.0, 1.0, 50)
    yaw = rng.uniform(-math.pi, math.pi, 50)
    point = slope.height_at(x, y)
    support = support_height_m(slope.height_at, x, y, yaw, 0.25)
    assert (support <= point + 1e-12).all()
    assert (point - support <= 0.25 * math.tan(math.radians(8.5)) + 1e-9).all()


def test_batched_shapes_and_bad_reach():
    flat = make_terrain("flat", seed=0)
    out = support_height_m(flat.height_at, np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)),
                           0.25)
    assert out.shape == (4, 3) and (out == 0.0).all()
    with pytest.raises(TerrainError, match="reach_m"):
        support_height_m(flat.height_at, np.zeros(1), np.zeros(1), np.zeros(1), -0.1)
