"""``ascento distill``: labels from the teacher of each observation's stair mode, the DAgger
buffer, a fit that moves the student to the off teacher while it stays on the on teacher, and a
run whose checkpoint resumes, exports and records its teachers."""
import json

import pytest
import torch

from ascento_core.config import ConfigError
from ascento_core.observation import observation_size
from ascento_train.distill import (STAIR_MODE_INDEX, DistillConfig, SampleBuffer,
                                   check_same_contract, distill, env_config_from_checkpoint,
                                   fit, load_teacher, mode_errors, student_mean,
                                   teacher_actions)
from ascento_train.export import _actor_from_checkpoint, export_checkpoint
from ascento_train.train import load_checkpoint, train

from conftest import small_config, snapshot, train_with_snapshots

OBS = observation_size()


def observations(n, stair_on, seed=0):
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(n, OBS, generator=g)
    obs[:, STAIR_MODE_INDEX] = stair_on.float()
    return obs


def test_the_shipped_distill_yaml_loads_and_states_every_default():
    from dataclasses import fields

    from ascento_train.distill import default_distill_config_path, load_distill_config

    assert load_distill_config() == DistillConfig()
    import yaml
    written = yaml.safe_load(default_distill_config_path().read_text())
    assert set(written) == {f.name for f in fields(DistillConfig)}
    with pytest.raises(ConfigError, match="learning_rate"):
        load_distill_config(overrides={"learning_rate": -1.0})


def test_each_row_is_labelled_by_the_teacher_of_its_stair_mode():
    on = torch.tensor([True, False, False, True, False])
    labels = teacher_actions(observations(5, on), lambda x: torch.ones(x.shape[0], 6),
                             lambda x: -2.0 * torch.ones(x.shape[0], 6))
    assert labels[on].eq(1.0).all() and labels[~on].eq(-2.0).all()
    only_off = teacher_actions(observations(3, torch.zeros(3, dtype=torch.bool)),
                               lambda x: 1 / 0, lambda x: torch.zeros(x.shape[0], 6))
    assert only_off.shape == (3, 6)


def test_buffer_keeps_the_newest_samples():
    buffer = SampleBuffer(5, 2, 1)
    buffer.add(torch.arange(6.0).reshape(3, 2), torch.tensor([[0.0], [1.0], [2.0]]))
    buffer.add(torch.arange(6.0, 14.0).reshape(4, 2), torch.tensor([[3.0], [4.0], [5.0], [6.0]]))
    assert buffer.size == 5
    assert sorted(buffer.labels[:, 0].tolist()) == [2.0, 3.0, 4.0, 5.0, 6.0]
    with pytest.raises(ValueError, match="exceeds"):
        buffer.add(torch.zeros(6, 2), torch.zeros(6, 1))
    obs, labels = buffer.sample(50, torch.Generator().manual_seed(0))
    # each sampled observation still sits beside its own label
    assert torch.equal(obs[:, 0], 2.0 * labels[:, 0]) and labels.min() >= 2.0


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    return train_with_snapshots(tmp_path_factory, max_iterations=3, snapshot_every=1)


def test_fit_moves_the_student_to_the_off_teacher_and_keeps_the_on_teacher(small_run):
    torch.manual_seed(0)
    student, _ = _actor_from_checkpoint(load_checkpoint(snapshot(small_run, 3)))
    teacher_on = load_teacher(snapshot(small_run, 3))
    teacher_off = load_teacher(snapshot(small_run, 1))
    on = torch.arange(2000) % 2 == 0
    obs = observations(2000, on, seed=1)
    labels = teacher_actions(obs, teacher_on.act, teacher_off.act)
    with torch.no_grad():
        before = mode_errors(student_mean(student, obs), labels, obs)
    assert before["mse_on"] < 1e-10 < before["mse_off"]  # the student starts as the on teacher
    assert before["off_share"] == pytest.approx(0.5)
    buffer = SampleBuffer(2000, OBS, 6)
    buffer.add(obs, labels)
    std = student.distribution.std_param.detach().clone()
    optimizer = torch.optim.Adam(student.mlp.parameters(), lr=1e-3)
    fit(student, optimizer, buffer, 400, 512, torch.Generator().manual_seed(0), 1.0)
    with torch.no_grad():
        after = mode_errors(student_mean(student, obs), labels, obs)
    assert after["mse_off"] < 0.2 * before["mse_off"]
    assert after["mse_on"] < 0.2 * before["mse_off"]
    assert torch.equal(student.distribution.std_param.detach(), std)


def test_a_teacher_of_another_contract_is_refused(small_run):
    student = load_checkpoint(snapshot(small_run, 3))
    teacher = load_teacher(snapshot(small_run, 1))
    teacher.fingerprint = "0000"
    with pytest.raises(ConfigError, match="--teacher-off .*fingerprint 0000 differs"):
        check_same_contract(student, snapshot(small_run, 3), {"off": teacher})


def test_a_distillation_run_resumes_exports_and_records_its_teachers(small_run, tmp_path):
    student_path, off_path = snapshot(small_run, 3), snapshot(small_run, 1)
    student = load_checkpoint(student_path)
    env_config = env_config_from_checkpoint(student, overrides={"run": {"seed": 5}})
    dcfg = DistillConfig(num_envs=8, num_steps_per_env=4, minibatch_size=16,
                         updates_per_iteration=3, buffer_iterations=2, snapshot_every_iterations=1)
    out = tmp_path / "distill"
    result = distill(env_config, dcfg, student_path, student_path, off_path, out, 3, quiet=True)
    body = load_checkpoint(out / "checkpoint.pt")
    assert result["distill_iterations"] == 3 and body["iter"] == student["iter"] + 3
    assert body["env_steps"] == student["env_steps"] + 3 * 8 * 4
    assert body["wall_time_s"] > student["wall_time_s"]
    assert sorted(p.name for p in (out / "snapshots").iterdir()) == [
        f"checkpoint_{i:06d}.pt" for i in (4, 5, 6)]
    record = body["distilled_from"]
    assert record["iterations"] == 3 and record["teacher_off"]["iteration"] == 1
    assert record["teacher_on"]["path"] == str(student_path) == record["student"]["path"]
    # the actor moved, the critic and the action std did not
    actor_changed = [k for k, v in body["actor_state_dict"].items()
                     if not torch.equal(v, student["actor_state_dict"][k])]
    assert actor_changed and all(k.startswith("mlp.") for k in actor_changed)
    for k, v in student["critic_state_dict"].items():
        assert torch.equal(body["critic_state_dict"][k], v), k
    rows = (out / "progress.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[0].startswith("iteration,env_steps,wall_time_s,mse_on,mse_off")
    export_checkpoint(out / "checkpoint.pt", tmp_path / "export")
    meta = json.loads((tmp_path / "export" / "metadata.json").read_text())
    assert meta["training"]["distilled_from"]["teacher_off"]["sha256"] == record["teacher_off"]["sha256"]
    again = distill(env_config, dcfg, out / "checkpoint.pt", student_path, off_path,
                    tmp_path / "again", 1, quiet=True)
    chain = load_checkpoint(tmp_path / "again" / "checkpoint.pt")["distilled_from"]
    assert again["iteration"] == body["iter"] + 1
    assert chain["student"]["distilled_from"]["iterations"] == 3 and chain["iterations"] == 1
    resumed = train(small_config(run={"max_iterations": body["iter"] + 1, "seed": 5}),
                    tmp_path / "resumed", out / "checkpoint.pt", quiet=True)
    assert resumed["iteration"] == body["iter"] + 1


def test_the_command_refuses_bad_input_naming_it(small_run, tmp_path, capsys):
    import argparse

    from ascento_train.distill import add_parser

    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers())
    ckpt = str(snapshot(small_run, 3))
    bad = tmp_path / "bad.yaml"
    bad.write_text("num_envs: 8\nminibatch_sise: 16\n")
    base = ["distill", "--teacher-on", ckpt, "--teacher-off", ckpt, "--run-dir", str(tmp_path / "d")]
    args = parser.parse_args(base + ["--iterations", "1", "--config", str(bad)])
    assert args.func(args) == 2
    assert "minibatch_sise" in capsys.readouterr().err
    args = parser.parse_args(base + ["--iterations", "0"])
    assert args.func(args) == 2
    assert "--iterations must be > 0" in capsys.readouterr().err
    args = parser.parse_args(base + ["--iterations", "1", "--student", str(tmp_path / "none.pt")])
    assert args.func(args) == 2
    assert "--student" in capsys.readouterr().err
