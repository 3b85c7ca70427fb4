"""``ascento average`` and ``ascento select --average``: the mean of snapshots' networks, the
normalizer's std from the mean variance, refusal of incompatible snapshots, and the record of
the sources carried into the exported metadata."""
import json

import pytest
import torch

from ascento_train.average import (AverageError, average_checkpoints, average_state_dicts,
                                   write_average)
from ascento_train.export import export_checkpoint, load_exported
from ascento_train.train import load_checkpoint

from conftest import snapshot, train_with_snapshots


def normalizer_state(mean, var, count):
    mean, var = torch.tensor([mean]), torch.tensor([var])
    return {"obs_normalizer._mean": mean, "obs_normalizer._var": var,
            "obs_normalizer._std": var.sqrt(), "obs_normalizer.count": torch.tensor(count)}


def test_floats_are_averaged_the_std_comes_from_the_mean_variance_and_counts_from_the_newest():
    older = dict(normalizer_state([0.0, 2.0], [1.0, 4.0], 100), **{"mlp.0.weight":
                 torch.tensor([[1.0, -3.0]])})
    newer = dict(normalizer_state([2.0, 4.0], [9.0, 16.0], 250), **{"mlp.0.weight":
                 torch.tensor([[3.0, 1.0]])})
    out = average_state_dicts([older, newer])
    assert torch.equal(out["mlp.0.weight"], torch.tensor([[2.0, -1.0]]))
    assert torch.equal(out["obs_normalizer._mean"], torch.tensor([[1.0, 3.0]]))
    assert torch.equal(out["obs_normalizer._var"], torch.tensor([[5.0, 10.0]]))
    # sqrt of the mean variance, not the mean of the stds (2 and 3 for the first entry)
    assert torch.allclose(out["obs_normalizer._std"], torch.tensor([[5.0, 10.0]]).sqrt())
    assert int(out["obs_normalizer.count"]) == 250
    assert out["mlp.0.weight"].dtype == torch.float32


@pytest.fixture(scope="module")
def run_with_snapshots(tmp_path_factory):
    return train_with_snapshots(tmp_path_factory, max_iterations=4, snapshot_every=1)


def test_average_of_snapshots_is_their_mean_with_the_newest_bookkeeping(run_with_snapshots):
    paths = [snapshot(run_with_snapshots, i) for i in (3, 1, 2)]  # order does not matter
    body = average_checkpoints(paths)
    sources = [load_checkpoint(p) for p in paths]
    for name, tensor in body["actor_state_dict"].items():
        if name.endswith("_std") or not torch.is_floating_point(tensor):
            continue
        expected = torch.stack([s["actor_state_dict"][name] for s in sources]).mean(0)
        assert torch.allclose(tensor, expected, atol=1e-7), name
    assert body["iter"] == 3 and body["env_steps"] == sources[0]["env_steps"]
    assert [s["iteration"] for s in body["averaged_from"]] == [1, 2, 3]
    # different snapshots, so the mean is none of them
    weight = "mlp.0.weight"
    assert not torch.equal(body["actor_state_dict"][weight], sources[0]["actor_state_dict"][weight])


def test_an_average_of_one_is_that_checkpoint(run_with_snapshots):
    path = snapshot(run_with_snapshots, 2)
    body, source = average_checkpoints([path]), load_checkpoint(path)
    for name, tensor in source["actor_state_dict"].items():
        assert torch.allclose(body["actor_state_dict"][name].to(tensor.dtype), tensor), name


def test_snapshots_of_another_contract_or_shape_or_a_repeated_iteration_are_refused(
        run_with_snapshots, tmp_path):
    good = snapshot(run_with_snapshots, 1)
    body = load_checkpoint(snapshot(run_with_snapshots, 2))
    body["contract_fingerprint"] = "000000000000"
    other_contract = tmp_path / "other_contract.pt"
    torch.save(body, other_contract)
    with pytest.raises(AverageError, match="contract_fingerprint"):
        average_checkpoints([good, other_contract])

    body = load_checkpoint(snapshot(run_with_snapshots, 2))
    body["actor_state_dict"]["mlp.0.weight"] = torch.zeros(3, 3)
    other_shape = tmp_path / "other_shape.pt"
    torch.save(body, other_shape)
    with pytest.raises(AverageError, match=r"mlp\.0\.weight has shape"):
        average_checkpoints([good, other_shape])

    with pytest.raises(AverageError, match="repeat an iteration"):
        average_checkpoints([good, good])
    with pytest.raises(AverageError, match="no checkpoints"):
        average_checkpoints([])


def test_an_exported_average_records_its_sources_and_loads(run_with_snapshots, tmp_path):
    averaged = tmp_path / "avg.pt"
    write_average([snapshot(run_with_snapshots, i) for i in (2, 3)], averaged)
    export_checkpoint(averaged, tmp_path / "export")
    _, contract = load_exported(tmp_path / "export")
    assert [s["iteration"] for s in contract.training["averaged_from"]] == [2, 3]
    assert contract.training["iterations"] == 3


def test_select_average_evaluates_the_mean_of_each_window_and_skips_short_ones(
        run_with_snapshots, capsys):
    from ascento_core.cli import main

    code = main(["select", "--run-dir", str(run_with_snapshots), "--trials", "2",
                 "--heights", "0.14", "--no-other", "--average", "3", "--since", "2", "--json"])
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert code == 0
    assert "iteration 2 has 1 snapshots before it" in captured.err
    # snapshots 1-4 plus checkpoint.pt (iteration 4, the same as the last snapshot)
    assert [r["iteration"] for r in out["rows"]] == [3, 4]
    assert [r["averaged_from"] for r in out["rows"]] == [[1, 2, 3], [2, 3, 4]]
    assert all("averages/average3_" in r["checkpoint"] for r in out["rows"])
    assert main(["select", "--run-dir", str(run_with_snapshots), "--average", "0"]) == 2
