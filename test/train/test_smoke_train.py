"""A short training run finishes, checkpoints, resumes and produces a loadable export; an
exploded env is reset and counted while the others go on."""
import json

import numpy as np
import torch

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
    # A killed run resumes from its last checkpoint and continues counting.
    resumed = train(small_config(run={"max_iterations": 3}), tmp_path / "run", resume=checkpoint,
                    quiet=True)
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
