"""The train benchmark reports env and raw physics throughput of the same batch."""
from ascento_train.bench import measure


def test_bench_reports_both_rates_and_their_ratio():
    result = measure(num_envs=8, steps=3, warmup=1)
    assert result["env_steps_per_s"] > 0 and result["raw_physics_policy_steps_per_s"] > 0
    assert result["ratio"] == round(result["env_steps_per_s"] / result["raw_physics_policy_steps_per_s"], 3)
    assert result["substeps"] == 10
