"""The spin-removing warm start measures and removes a wheel differential (ascento_train.warm_start)."""
import torch

from ascento_train.train import load_checkpoint, train
from ascento_train.warm_start import last_layer_bias_key, remove_wheel_spin

from conftest import small_config


def test_a_hand_made_spinning_actor_is_unspun(tmp_path):
    train(small_config(), tmp_path / "run", quiet=True)
    checkpoint = load_checkpoint(tmp_path / "run" / "checkpoint.pt")
    key = last_layer_bias_key(checkpoint["actor_state_dict"])
    assert key == "mlp.4.bias"  # two hidden layers of 32: Linear, ELU, Linear, ELU, Linear
    bias = checkpoint["actor_state_dict"][key]
    # Wheels (joint order: 4 leg joints, then left and right wheel) driven apart: +-25 rad/s.
    bias[4] += 2.5
    bias[5] -= 2.5
    spun = bias.clone()
    report = remove_wheel_spin(checkpoint, num_envs=16, steps=100)
    assert report["removed_differential"] > 2.0
    assert abs(report["differential_after"]) < 0.5 * report["removed_differential"]
    assert report["yaw_rate_abs_mean_after_rad_s"] < 0.5 * report["yaw_rate_abs_mean_before_rad_s"]
    d = report["removed_differential"]
    torch.testing.assert_close(bias[4], spun[4] - d)
    torch.testing.assert_close(bias[5], spun[5] + d)
    torch.testing.assert_close(bias[:4], spun[:4])
    assert checkpoint["pos_bias"] == {"history": [], "active": True}
