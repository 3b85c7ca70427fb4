"""critic_inputs.time_left: the critic's extra input, its validation, and the widening of a
checkpoint trained without it (the value unchanged at the start, training goes on)."""
import numpy as np
import pytest
import torch

from ascento_core.config import ConfigError
from ascento_train.env import AscentoStairEnv
from ascento_train.train import (TIME_LEFT_MEAN, TIME_LEFT_VAR, build_algorithm,
                                 load_checkpoint, train, widen_critic_for_time_left)

from conftest import small_config

TIME_LEFT = {"critic_inputs": {"time_left": True}}


def no_randomness(**extra):
    return small_config(randomization={"observation_noise_level": 0.0, "delay_probability": 0.0,
                                       "push_max_speed_m_s": 0.0}, **extra)


def test_time_left_is_the_last_critic_input_and_counts_down_by_one_step_per_step():
    env = AscentoStairEnv(no_randomness(**TIME_LEFT))
    plain = AscentoStairEnv(no_randomness())
    assert env.critic_size == plain.critic_size + 1 == 227
    env.step_count[:] = np.arange(8) * 30
    obs = env._compute_observations(np.ones(8, dtype=bool))
    np.testing.assert_allclose(obs["critic"][:, -1].numpy(), (300 - np.arange(8) * 30) / 300,
                               atol=1e-6)
    before = env.step_count.copy()
    obs = env.step(torch.zeros(8, 6))[0]
    running = env.step_count == before + 1  # the envs that did not end in this step
    assert running.any()
    expected = (env.episode_steps - env.step_count) / 300.0
    np.testing.assert_allclose(obs["critic"][:, -1].numpy(), expected, atol=1e-6)
    # The other inputs are those of the critic without it.
    assert obs["critic"].shape == (8, 227)


def test_time_left_with_the_no_privileged_ablation_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match="critic_inputs.time_left"):
        small_config(ablation={"no_privileged": True}, **TIME_LEFT)


def test_widened_checkpoint_has_the_same_value_and_trains_on(tmp_path, capsys):
    train(small_config(), tmp_path / "run", quiet=True)
    path = tmp_path / "run" / "checkpoint.pt"
    checkpoint = load_checkpoint(path)
    env_old = AscentoStairEnv(no_randomness())
    old = build_algorithm(env_old, small_config())
    old.load(load_checkpoint(path), None, strict=True)
    widen_critic_for_time_left(checkpoint)
    assert checkpoint["critic_size"] == 227
    normalizer = {k.rsplit(".", 1)[1]: v for k, v in checkpoint["critic_state_dict"].items()
                  if "obs_normalizer._" in k}
    assert normalizer["_mean"][0, -1] == TIME_LEFT_MEAN
    assert normalizer["_var"][0, -1] == pytest.approx(TIME_LEFT_VAR)
    env_new = AscentoStairEnv(no_randomness(**TIME_LEFT))
    new = build_algorithm(env_new, small_config(**TIME_LEFT))
    new.load(checkpoint, None, strict=True)
    critic_obs = env_new.get_observations()
    assert critic_obs["critic"].shape[1] == 227
    # Any time left: the widened critic's value is the old one's on the other 226 inputs.
    for value in (0.0, 0.7, 1.3):
        critic_obs["critic"][:, -1] = value
        narrow = critic_obs.clone()
        narrow["critic"] = critic_obs["critic"][:, :226]
        with torch.no_grad():
            np.testing.assert_allclose(new.critic(critic_obs).numpy(),
                                       old.critic(narrow).numpy(), atol=1e-6)
    # A resume with the overlay widens the saved critic and trains on from there; a checkpoint
    # that already has the input resumes as it is.
    resumed = train(small_config(run={"max_iterations": 3}, **TIME_LEFT), tmp_path / "run",
                    resume=path, quiet=True)
    assert "critic_inputs.time_left: the checkpoint's critic had 226 inputs" in capsys.readouterr().out
    assert resumed["iteration"] == 3
    body = load_checkpoint(path)
    assert body["critic_size"] == 227 and body["config"]["critic_inputs"]["time_left"]
    assert body["critic_state_dict"]["mlp.0.weight"][:, -1].abs().sum() > 0  # it learned on it
    resumed = train(small_config(run={"max_iterations": 4}, **TIME_LEFT), tmp_path / "run",
                    resume=path, quiet=True)
    assert resumed["iteration"] == 4
    # Without the overlay, a checkpoint with the input is refused, naming the key.
    with pytest.raises(ConfigError, match="critic_inputs.time_left: true, this config has it "
                                          "false"):
        train(small_config(run={"max_iterations": 5}), tmp_path / "run", resume=path, quiet=True)


def test_widening_refuses_a_checkpoint_whose_shapes_disagree(tmp_path):
    train(small_config(), tmp_path / "run", quiet=True)
    checkpoint = load_checkpoint(tmp_path / "run" / "checkpoint.pt")
    checkpoint["critic_size"] = 225
    with pytest.raises(ValueError, match="226 inputs, the checkpoint says 225"):
        widen_critic_for_time_left(checkpoint)
