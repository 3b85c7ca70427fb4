"""A short training run finishes, checkpoints, resumes and produces a loadable export; an
exploded env is reset and counted while the others go on."""
import json

import numpy as np
import pytest
import torch

from ascento_core.config import ConfigError
from ascento_train.env import AscentoStairEnv
from ascento_train.export import export_checkpoint, load_exported
from ascento_train.train import load_checkpoint, train

from conftest import small_config


def test_short_training_run_exports_and_resumes(tmp_path):
    config = small_config()
    result = train(config, tmp_path / "run", quiet=True)
    assert result["iteration"] == 2 and result["env_steps"] == 2 * 8 * 4
    checkpoint = tmp_path / "run" / "checkpoint.pt"
    body = load_checkpoint(checkpoint)
    assert body["iter"] == 2 and body["critic_size"] == 226
    rows = (tmp_path / "run" / "progress.csv").read_text().strip().splitlines()
    assert len(rows) == 3 and rows[0].startswith("iteration,env_steps,wall_time_s")
    assert rows[0].endswith(",yaw_rate_abs_mean_rad_s")
    # A killed run resumes from its last checkpoint and continues counting.
    resumed = train(small_config(run={"max_iterations": 3}), tmp_path / "run", resume=checkpoint,
                    quiet=False)  # the console line too
    assert resumed["iteration"] == 3 and resumed["env_steps"] == 3 * 8 * 4
    paths = export_checkpoint(checkpoint, tmp_path / "actor")
    module, contract = load_exported(tmp_path / "actor")
    assert module(torch.zeros(1, 27)).shape == (1, 6)
    assert contract.training["env_steps"] == 3 * 8 * 4
    assert contract.training["wall_time_s"] > 0
    assert json.loads((tmp_path / "actor" / "metadata.json").read_text())["fingerprint"]
    assert set(paths) == {"torchscript", "onnx", "metadata"}


def test_exploded_physics_resets_that_env_and_counts_it():
    env = AscentoStairEnv(small_config())
    env.physics._state[3, 1 + 7:] = np.nan  # joint angles of env 3 become NaN
    obs, rew, done, _ = env.step(torch.zeros(8, 6))
    assert env.counters["physics_resets"] == 1
    assert bool(done[3]) and torch.isfinite(rew).all()
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(obs["critic"]).all()
    assert np.isfinite(env.physics.qpos).all()
    obs, rew, done, _ = env.step(torch.zeros(8, 6))
    assert torch.isfinite(obs["policy"]).all()


def test_min_action_std_bounds_the_sampling_std_of_every_action():
    from ascento_train.train import build_algorithm, effective_action_std

    config = small_config(ppo={"min_action_std": 0.2})
    env = AscentoStairEnv(config)
    alg = build_algorithm(env, config)
    with torch.no_grad():
        alg.get_policy().distribution.std_param.copy_(torch.tensor([0.01, 0.5, 0.2, 0.0, 0.3,
                                                                    0.05]))
    np.testing.assert_allclose(effective_action_std(alg, config), [0.2, 0.5, 0.2, 0.2, 0.3, 0.2])
    obs = env.get_observations()
    actions = torch.stack([alg.act(obs) for _ in range(400)])  # (400, envs, 6)
    spread = (actions - actions.mean(0)).reshape(-1, 6).std(0).numpy()
    np.testing.assert_allclose(spread, [0.2, 0.5, 0.2, 0.2, 0.3, 0.2], rtol=0.1)


def test_a_run_dir_logged_with_other_columns_keeps_its_rows_and_starts_a_new_log(tmp_path):
    run = tmp_path / "run"
    train(small_config(), run, quiet=True)
    checkpoint = run / "checkpoint.pt"
    progress = run / "progress.csv"
    old = progress.read_text().splitlines()
    # As an older version wrote it: without the last column.
    progress.write_text("\n".join(",".join(r.split(",")[:-1]) for r in old) + "\n")
    train(small_config(run={"max_iterations": 3}), run, resume=checkpoint, quiet=True)
    kept = run / "progress.before_iteration_2.csv"
    assert kept.read_text().splitlines()[0] == ",".join(old[0].split(",")[:-1])
    rows = progress.read_text().strip().splitlines()
    assert rows[0] == old[0] and len(rows) == 2 and rows[1].startswith("3,")


def test_episode_yaw_rate_diagnostic_is_the_mean_absolute_base_yaw_rate():
    env = AscentoStairEnv(small_config())
    env.reset()
    seen = np.zeros(env.num_envs)
    steps = 0
    for _ in range(5):
        env.step(torch.zeros(env.num_envs, 6))
        steps += 1
        seen += np.abs(env.physics.qvel[:, 5])
    assert (env.step_count == steps).all()  # no env ended: the sums are whole episodes so far
    np.testing.assert_allclose(env.episode_yaw_rate_abs_sum, seen, rtol=1e-9, atol=1e-12)
    assert seen.max() > 0.0


def test_resume_switches_reward_2_per_column_and_refuses_to_switch_back(tmp_path, capsys):
    train(small_config(), tmp_path / "run", quiet=True)
    checkpoint = tmp_path / "run" / "checkpoint.pt"
    assert "per_column" not in load_checkpoint(checkpoint)["pos_bias"]
    per_column = small_config(run={"max_iterations": 3}, rewards={"pos_bias_per_column": True})
    train(per_column, tmp_path / "run", resume=checkpoint, quiet=True)
    assert "starts one per column, all on" in capsys.readouterr().out
    saved = load_checkpoint(checkpoint)["pos_bias"]["per_column"]
    assert len(saved) == 2 and all(s["active"] for s in saved)
    with pytest.raises(ValueError, match="rewards.pos_bias_per_column"):
        train(small_config(run={"max_iterations": 4}), tmp_path / "run", resume=checkpoint,
              quiet=True)


def test_fresh_critic_forks_a_checkpoint_into_the_no_privileged_ablation(tmp_path, capsys):
    train(small_config(), tmp_path / "main", quiet=True)
    checkpoint = tmp_path / "main" / "checkpoint.pt"
    main = load_checkpoint(checkpoint)
    no_privileged = small_config(ablation={"no_privileged": True}, run={"max_iterations": 3})
    with pytest.raises(ConfigError, match="critic input size 226 differs.*--fresh-critic"):
        train(no_privileged, tmp_path / "fork", resume=checkpoint, quiet=True)
    # Ends at the iteration the checkpoint was at (2): the fork is saved without an update,
    # so its actor is the checkpoint's and its critic a new one of 27 inputs.
    train(small_config(ablation={"no_privileged": True}, run={"max_iterations": 2}),
          tmp_path / "fork", resume=checkpoint, quiet=True, fresh_critic=True)
    assert "--fresh-critic: the actor from" in capsys.readouterr().out
    fork = load_checkpoint(tmp_path / "fork" / "checkpoint.pt")
    assert fork["critic_size"] == 27 and fork["iter"] == 2
    assert fork["env_steps"] == main["env_steps"]
    for key, value in main["actor_state_dict"].items():
        assert torch.equal(fork["actor_state_dict"][key], value), key
    assert fork["critic_state_dict"]["mlp.0.weight"].shape[1] == 27
    # and it trains on from there
    resumed = train(no_privileged, tmp_path / "fork", resume=tmp_path / "fork" / "checkpoint.pt",
                    quiet=True)
    assert resumed["iteration"] == 3
