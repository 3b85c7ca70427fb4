"""Invalid configuration fails before training, naming the key."""
import pytest

from ascento_core.config import ConfigError
from ascento_train.train import main_config_check

from conftest import small_config


@pytest.mark.parametrize("overrides, key", [
    ({"terrain": {"columns": ["stairs", "lava"]}}, "terrain.columns[1]"),
    ({"terrain": {"step_heights_m": [0.14, -0.1]}}, "terrain.step_heights_m"),
    ({"task": {"min_base_height_m": -0.2}}, "task.min_base_height_m"),
    ({"task": {"episode_length_s": 1.0}}, "task.reward_window_s"),
    ({"randomization": {"friction_range": [1.0, 0.2]}}, "randomization.friction_range"),
    ({"sim": {"physics_timestep_s": 0.001}}, "sim.physics_timestep_s"),
    ({"sim": {"control_period_s": 0.025, "physics_timestep_s": 0.002}}, "sim.control_period_s"),
    ({"ppo": {"num_envz": 4}}, "ppo.num_envz"),
    ({"rewards": {"position": "ten"}}, "rewards.position"),
    ({"terrain": {"column_env_weights": [1.0]}}, "terrain.column_env_weights"),
    ({"terrain": {"column_env_weights": [0.0, 0.0]}}, "terrain.column_env_weights"),
    ({"terrain": {"column_env_weights": [1.0, -1.0]}}, "terrain.column_env_weights"),
    ({"terrain": {"stairs_single_step_rows": 3, "num_levels": 2}},
     "terrain.stairs_single_step_rows"),
    ({"task": {"stair_mode_on_other_terrains_fraction": 1.5}},
     "task.stair_mode_on_other_terrains_fraction"),
])
def test_bad_config_names_the_key(overrides, key):
    with pytest.raises(ConfigError) as error:
        small_config(**overrides)
    assert key in str(error.value)


def test_observation_size_mismatch_refuses_resume(tmp_path):
    from ascento_train.env import AscentoStairEnv
    from ascento_train.train import check_resume_compatible

    env = AscentoStairEnv(small_config())
    checkpoint = {"observation_terms": [{"name": "base_angular_velocity", "size": 3}],
                  "critic_size": env.critic_size}
    with pytest.raises(ConfigError, match="observation layout"):
        check_resume_compatible(checkpoint, env, tmp_path / "c.pt")
    assert main_config_check(["--ablation", "no_bool", "--num-envs", "4"]) == 0
    assert main_config_check(["--overlay", str(tmp_path / "missing.yaml")]) == 2


def _shipped_overlays():
    from ascento_core.paths import share_dir
    # distill.yaml is ascento distill's own file, not a training overlay (test_distill.py).
    return sorted(p for p in (share_dir("ascento_train") / "config").glob("*.yaml")
                  if p.name not in ("train.yaml", "distill.yaml"))


@pytest.mark.parametrize("overlay", _shipped_overlays(), ids=lambda p: p.name)
def test_every_shipped_overlay_loads_on_train_yaml(overlay):
    # An overlay with a misspelt or renamed key would otherwise fail only when a run starts.
    from ascento_train.config import load_train_config
    load_train_config(overlays=[overlay])


def test_shipped_actors_record_a_config_that_still_loads():
    # The evaluation rebuilds a shipped actor's training config from its metadata record.
    import json
    from ascento_core.config import load_config
    from ascento_core.paths import models_dir
    from ascento_train.config import TrainConfig

    def flat(tree, prefix=""):
        out = {}
        for key, value in tree.items():
            if isinstance(value, dict):
                out.update(flat(value, f"{prefix}{key}."))
            else:
                out[f"{prefix}{key}"] = value
        return out

    defaults = flat(TrainConfig().to_dict())
    metadata_files = sorted((models_dir() / "actors").glob("*/metadata.json"))
    assert metadata_files
    for path in metadata_files:
        recorded = flat(json.loads(path.read_text())["training"]["config"])
        loaded = flat(load_config(TrainConfig, json.loads(path.read_text())["training"]["config"],
                                  source=str(path)).to_dict())
        assert {k: loaded[k] for k in recorded} == recorded, path
        # Keys added after the actor was trained take their schema default (what it trained with).
        assert {k: loaded[k] for k in loaded.keys() - recorded.keys()} == \
            {k: defaults[k] for k in loaded.keys() - recorded.keys()}, path
