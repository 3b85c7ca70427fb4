"""Small, fast training fixtures: few envs on a 2 x 2 curriculum."""
import pytest

from ascento_train.config import load_train_config


def small_config(**overrides):
    base = {"terrain": {"columns": ["stairs", "slope"], "num_levels": 2},
            "ppo": {"num_envs": 8, "num_steps_per_env": 4, "num_mini_batches": 2,
                    "num_learning_epochs": 1, "actor_hidden_dims": [32, 32],
                    "critic_hidden_dims": [32, 32]},
            "run": {"max_iterations": 2, "save_interval_s": 1000.0}}
    from ascento_core.config import deep_merge
    return load_train_config(overrides=deep_merge(base, overrides))


@pytest.fixture
def config():
    return small_config()


def train_with_snapshots(tmp_path_factory, max_iterations: int, snapshot_every: int):
    """A small run's folder with a snapshot every ``snapshot_every`` iterations."""
    from ascento_train.train import train

    run_dir = tmp_path_factory.mktemp("run")
    train(small_config(run={"max_iterations": max_iterations,
                            "snapshot_every_iterations": snapshot_every}), run_dir, quiet=True)
    return run_dir


def snapshot(run_dir, iteration):
    """A snapshot of ``train_with_snapshots``' run (``ascento_train.train.snapshot_path``'s name,
    without creating the folder)."""
    return run_dir / "snapshots" / f"checkpoint_{iteration:06d}.pt"
