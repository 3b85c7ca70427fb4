"""The actor observation contract: the paper's order, sizes, scales; golden values."""
import numpy as np
import pytest

from ascento_core.math3d import projected_gravity, quat_from_axis_angle, quat_from_yaw
from ascento_core.observation import (
    ACTOR_TERMS, ActorObservationInputs, assemble, build_actor_observation, goal_direction,
    heading_error, observation_labels, observation_size, raw_terms, term_slices,
)

PAPER_TABLE = [  # name, size, scale, noise (Table "Observation & Privileged Information")
    ("base_angular_velocity", 3, 0.25, 0.2), ("projected_gravity", 3, 1.0, 0.05),
    ("goal_direction", 2, 1.0, 0.0), ("heading_error", 1, 1.0, 0.0),
    ("height_command", 1, 1.0, 0.0), ("stair_mode", 1, 1.0, 0.0),
    ("joint_positions", 4, 1.0, 0.01), ("joint_velocities", 6, 0.05, 1.5),
    ("last_action", 6, 1.0, 0.0),
]


def test_terms_match_the_paper_table():
    assert [(t.name, t.size, t.scale, t.noise) for t in ACTOR_TERMS] == PAPER_TABLE
    assert observation_size() == 27
    assert len(observation_labels()) == 27
    assert term_slices()["joint_velocities"] == slice(15, 21)


def _inputs(n=1):
    return ActorObservationInputs(
        base_angular_velocity=np.tile([0.4, -0.8, 1.2], (n, 1)),
        base_quat_wxyz=np.tile(quat_from_axis_angle([0, 1, 0], 0.3), (n, 1)),
        goal_direction=np.tile([0.6, -0.2], (n, 1)),
        heading_error=np.full(n, 0.25),
        height_command=np.full(n, 0.42),
        stair_mode=np.ones(n),
        joint_positions=np.tile([0.1, -0.2, 0.3, -0.4], (n, 1)),
        joint_velocities=np.tile([1.0, 2.0, -3.0, 4.0, 10.0, -20.0], (n, 1)),
        last_action=np.tile([0.5, -0.5, 0.25, -0.25, 1.0, -1.0], (n, 1)),
    )


def test_golden_vector():
    obs = build_actor_observation(_inputs())
    # pitch +0.3 rad about y: gravity in the base frame is (sin 0.3, 0, -cos 0.3)
    expected = np.array([
        0.1, -0.2, 0.3,
        np.sin(0.3), 0.0, -np.cos(0.3),
        0.6, -0.2, 0.25, 0.42, 1.0,
        0.1, -0.2, 0.3, -0.4,
        0.05, 0.1, -0.15, 0.2, 0.5, -1.0,
        0.5, -0.5, 0.25, -0.25, 1.0, -1.0,
    ], dtype=np.float32)
    np.testing.assert_allclose(obs[0], expected, atol=1e-6)


def test_projected_gravity_upright_and_rolled():
    np.testing.assert_allclose(projected_gravity(np.array([[1.0, 0, 0, 0]])), [[0, 0, -1]], atol=1e-12)
    rolled = projected_gravity(quat_from_axis_angle([1, 0, 0], np.pi / 2)[None])
    np.testing.assert_allclose(rolled, [[0, -1, 0]], atol=1e-12)
    # yaw does not change projected gravity
    yawed = projected_gravity(quat_from_yaw(np.array([1.3])))
    np.testing.assert_allclose(yawed, [[0, 0, -1]], atol=1e-12)


def test_goal_direction_heading_frame_and_clip():
    # goal 3 m to the world +y, robot facing +y: straight ahead, clipped to 1 m
    g = goal_direction(np.array([[0.0, 3.0]]), np.array([[0.0, 0.0]]), np.array([np.pi / 2]))
    np.testing.assert_allclose(g, [[1.0, 0.0]], atol=1e-12)
    # within the clip radius the relative position passes unchanged: hold position is (0, 0)
    g = goal_direction(np.array([[0.3, 0.0]]), np.array([[0.0, 0.0]]), np.array([0.0]))
    np.testing.assert_allclose(g, [[0.3, 0.0]], atol=1e-12)
    np.testing.assert_allclose(goal_direction(np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1)), [[0, 0]])


def test_heading_error_wraps():
    np.testing.assert_allclose(heading_error(np.array([3.0]), np.array([-3.0])), [6.0 - 2 * np.pi])


def test_noise_is_uniform_bounded_and_only_on_noisy_terms():
    rng = np.random.default_rng(0)
    clean = build_actor_observation(_inputs(2000))
    noisy = build_actor_observation(_inputs(2000), rng=rng, noise_level=1.0)
    delta = noisy - clean
    for term, sl in zip(ACTOR_TERMS, term_slices().values()):
        bound = term.noise * term.scale
        if bound == 0:
            assert np.all(delta[:, sl] == 0), term.name
        else:
            assert np.abs(delta[:, sl]).max() <= bound + 1e-6, term.name
            assert np.abs(delta[:, sl]).max() > 0.9 * bound, term.name


def test_assemble_refuses_other_layouts():
    raw = raw_terms(_inputs())
    raw.pop("stair_mode")
    with pytest.raises(ValueError, match="differ from the contract"):
        assemble(raw)
    raw = raw_terms(_inputs())
    raw["joint_positions"] = np.zeros((1, 6))
    with pytest.raises(ValueError, match="joint_positions"):
        assemble(raw)
