"""The train benchmark reports env and raw physics throughput of the same batch."""
from ascento_train.bench import measure


def test_bench_reports_both_rates_and_their_ratio():
    result = measure(num_envs=8, steps=3, warmup=1)
    assert result["env_steps_per_s"] > 0 and result["raw_physics_policy_steps_per_s"] > 0
    assert result["ratio"] == round(result["env_steps_per_s"] / result["raw_physics_policy_steps_per_s"], 3)
    assert result["substeps"] == 10


def test_the_physics_counts_the_env_steps_it_took_and_the_time_inside_them(config):
    import numpy as np
    import torch

    from ascento_train.env import AscentoStairEnv

    env = AscentoStairEnv(config)
    physics = env.physics
    assert physics.stepped_env_substeps == 0 and physics.step_wall_s == 0.0
    env.step(torch.zeros(config.ppo.num_envs, 6))
    assert physics.stepped_env_substeps == config.ppo.num_envs * env.decimation
    after_all = physics.step_wall_s
    assert after_all > 0.0
    # Only the masked envs count: what an eval cell steps once some of its trials have ended.
    active = np.zeros(config.ppo.num_envs, dtype=bool)
    active[[1, 4, 6]] = True
    env.active_envs = active
    env.step(torch.zeros(config.ppo.num_envs, 6))
    assert physics.stepped_env_substeps == (config.ppo.num_envs + 3) * env.decimation
    assert physics.step_wall_s > after_all


def _shipped_actor():
    from ascento_bringup.actors import default_actor
    from ascento_core.paths import models_dir

    return default_actor(models_dir() / "actors").folder


def test_eval_bench_splits_a_cell_into_physics_and_task_time_and_probes_each_kind():
    import pytest

    from ascento_train.bench import measure_eval

    result = measure_eval(_shipped_actor(), trials=8, probe_steps=2)
    assert result["terrain"] == "other_terrains" and result["trials"] == 8
    assert 0.0 < result["physics_s"] <= result["cell_wall_s"]
    assert result["task_s"] == pytest.approx(result["cell_wall_s"] - result["physics_s"], abs=0.011)
    # Every stepped env took the policy period's substeps, and no trial runs past its 6 s.
    steps = result["physics_env_steps"]
    assert steps % 10 == 0 and 0 < steps <= 8 * 300 * 10
    assert result["physics_us_per_env_step"] == pytest.approx(
        1e6 * result["physics_s"] * result["physics_threads"] / steps, rel=0.01)
    assert result["physics_floor_at_target_trials_s"] == pytest.approx(
        result["physics_s"] * 2000 / 8, abs=0.06)
    assert set(result["physics_us_per_env_step_by_kind"]) == {
        "obstacles", "pyramid", "rough_pyramid", "slope"}
    assert all(v > 0 for v in result["physics_us_per_env_step_by_kind"].values())


def test_eval_bench_refuses_a_step_cell_without_a_height_and_a_bad_trial_count():
    import pytest

    from ascento_train.bench import measure_eval

    with pytest.raises(ValueError, match="--height-m"):
        measure_eval(_shipped_actor(), trials=4, terrain="step", height_m=None)
    with pytest.raises(ValueError, match="--trials"):
        measure_eval(_shipped_actor(), trials=0)
