"""Training's fall checks: each cause, their reporting order, and the low-base check's support."""
import numpy as np
import pytest
import torch

from ascento_core.math3d import quat_from_axis_angle
from ascento_train.env import TERMINATION_CAUSES, AscentoStairEnv

from conftest import small_config


def state(n):
    return {"quat": np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)), "body_contacts": np.zeros((n, 3)),
            "height_above_support": np.full(n, 0.35), "base_xy": np.zeros((n, 2))}


def test_each_cause_and_the_order_they_are_reported_in():
    env = AscentoStairEnv(small_config())
    s = state(8)
    s["body_contacts"][1, 0] = 1.0                       # base
    s["body_contacts"][2, 2] = 1.0                       # right thigh
    s["quat"][3] = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), 1.2)  # 69 deg > 60
    s["height_above_support"][4] = 0.1                   # low base
    s["base_xy"][5] = (env.tiles.half_extent_m, 0.0)     # off the tile
    s["body_contacts"][6] = (1.0, 1.0, 0.0)              # base and thigh: base first
    s["quat"][7] = s["quat"][3]
    s["height_above_support"][7] = 0.1                   # tilted and low: tilt first
    fell = env._terminations(s)
    assert fell.tolist() == [False] + [True] * 7
    names = [TERMINATION_CAUSES[c] if c >= 0 else None for c in env.termination_cause]
    assert names == [None, "base_contact", "thigh_contact", "tilt", "low_base", "off_tile",
                     "base_contact", "tilt"]


def test_tilt_just_under_the_limit_is_not_a_fall():
    env = AscentoStairEnv(small_config())
    s = state(1)
    s["quat"][0] = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), 1.0)  # 57 deg < 60
    assert not env._terminations(s)[0] and env.termination_cause[0] == -1


def test_episodes_report_their_cause_and_time_outs_report_none():
    env = AscentoStairEnv(small_config(task={"episode_length_s": 0.1, "reward_window_s": 0.1}))
    # Knock every env over: joint targets far off, wheels spinning; most fall within 5 steps,
    # the rest time out.
    causes = []
    for _ in range(5):
        _, _, done, extras = env.step(torch.full((8, 6), 3.0))
        episodes = extras.get("episodes")
        if episodes is not None:
            for fell, cause in zip(episodes["fell"], episodes["cause"]):
                assert (cause >= 0) == bool(fell)
                causes.append(int(cause))
    assert causes, "no episode ended in 5 steps of a 0.1 s episode"
    assert all(-1 <= c < len(TERMINATION_CAUSES) for c in causes)


def test_a_base_over_a_step_edge_at_ride_height_is_low_only_without_the_support_reach():
    def env_over_the_edge(reach_m):
        env = AscentoStairEnv(small_config(task={"low_base_support_reach_m": reach_m},
                                           terrain={"stairs_single_step_rows": 2}))
        i = next(i for i, t in enumerate(env.tile_ids) if "step_x_m" in env.tiles.tiles[t].terrain.info)
        info = env.tiles.tiles[env.tile_ids[i]].terrain.info
        qpos = env.physics.qpos[[i]].copy()
        # Just past the riser, facing the step, 0.12 m above its top (under 0.15 m).
        qpos[0, :3] = (info["step_x_m"] + 0.05, 0.0, info["top_height_m"] + 0.12)
        qpos[0, 3:7] = (1.0, 0.0, 0.0, 0.0)
        env.physics.set_state(np.array([i]), qpos, np.zeros_like(env.physics.qvel[[i]]))
        s = env._read_state()
        # Contacts are the last physics step's (before the teleport): none, for this test.
        s["body_contacts"] = np.zeros_like(s["body_contacts"])
        env._terminations(s)
        return s, env.termination_cause[i] == TERMINATION_CAUSES.index("low_base"), info, i

    s, low, info, i = env_over_the_edge(0.0)
    assert s["height_above_support"][i] == pytest.approx(0.12, abs=0.02) and low
    s, low, info, i = env_over_the_edge(0.25)
    assert s["height_above_support"][i] == pytest.approx(info["top_height_m"] + 0.12, abs=0.02)
    assert not low


def test_without_thigh_termination_a_thigh_contact_is_no_fall_and_the_base_still_is():
    env = AscentoStairEnv(small_config(task={"terminate_on_thigh_contact": False}))
    s = state(4)
    s["body_contacts"][1, 1] = 1.0                       # left thigh only
    s["body_contacts"][2] = (0.0, 1.0, 1.0)              # both thighs
    s["body_contacts"][3] = (1.0, 1.0, 0.0)              # base and a thigh
    fell = env._terminations(s)
    assert fell.tolist() == [False, False, False, True]
    assert env.termination_cause.tolist() == [-1, -1, -1, TERMINATION_CAUSES.index("base_contact")]
    strict = AscentoStairEnv(small_config())
    assert strict._terminations(s).tolist() == [False, True, True, True]


def test_thigh_contact_overlay_loads_and_a_positive_penalty_fails_naming_the_key():
    from ascento_core.config import ConfigError
    from ascento_train.config import load_train_config

    from ascento_core.paths import config_file

    config = load_train_config(overlays=[config_file("ascento_train", "thigh_contact_penalized.yaml")])
    assert config.task.terminate_on_thigh_contact is False
    assert config.rewards.thigh_contact == -1.0
    with pytest.raises(ConfigError, match="rewards.thigh_contact"):
        small_config(rewards={"thigh_contact": 1.0})


def test_the_contact_that_ends_an_episode_is_kept_past_its_reset():
    """The eval counts thigh touches from ``last_body_contacts``: the reset in the same step
    rewrites the physics' contact reading, so the touch that ended the trial reads as none
    there (the eval's thigh-touch rate read 0.0 under the protocol's rule until this)."""
    env = AscentoStairEnv(small_config(), num_envs=4)
    qpos, qvel = env.physics.qpos.copy(), np.zeros_like(env.physics.qvel)
    qpos[0, 2] -= 0.3  # upright, pushed down until both thighs are in the ground, base clear
    env.physics.set_state(np.array([0]), qpos[:1], qvel[:1])
    _, _, done, extras = env.step(torch.zeros(4, 6))
    assert done[0] and [TERMINATION_CAUSES[c] for c in extras["episodes"]["cause"]] == ["thigh_contact"]
    assert env.last_body_contacts[0, 0] == 0 and (env.last_body_contacts[0, 1:3] > 0).all()
    assert not (env.physics.sensordata_max[0, env.sensors.body_contacts] > 0).any()
    assert not env.last_body_contacts[1:].any()
