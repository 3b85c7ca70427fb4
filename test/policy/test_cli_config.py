"""`ascento policy --check` (exit codes and messages) and configuration errors naming the key."""
import json
import subprocess
import sys

import pytest

from ascento_core.config import ConfigError
from ascento_policy.settings import load_settings
from policy_actors import small_mlp, write_actor


def check(model) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ascento_core.cli", "policy", "--check",
                           "--model", str(model)], capture_output=True, text=True, timeout=120)


def test_check_accepts_a_valid_actor_and_prints_the_fingerprint(torchscript_actor):
    from ascento_core.contract import load_contract

    done = check(torchscript_actor)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["fingerprint"] == load_contract(torchscript_actor.with_name("metadata.json")).fingerprint
    assert report["observation_size"] == 27 and report["action_size"] == 6


def test_recorded_spinning_rate_reads_the_evaluation_record():
    from ascento_policy.cli import recorded_spinning_rate

    assert recorded_spinning_rate({}) is None
    assert recorded_spinning_rate({"cells": [{"success_rate": 0.9}]}) is None  # before 2026-12-18
    assert recorded_spinning_rate({"cells": [{"spinning_rate": 0.02}, {"spinning_rate": 0.7},
                                             {"success_rate": 1.0}]}) == 0.7


def test_check_warns_about_an_actor_whose_evaluation_says_it_spins(torchscript_actor, tmp_path):
    import shutil

    folder = tmp_path / "spinner"
    shutil.copytree(torchscript_actor.parent, folder)
    metadata = json.loads((folder / "metadata.json").read_text())
    metadata["evaluation"] = {"cells": [{"terrain": "other_terrains", "spinning_rate": 0.95}]}
    (folder / "metadata.json").write_text(json.dumps(metadata))
    done = check(folder / torchscript_actor.name)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1])["spinning_rate_in_evaluation"] == 0.95
    assert "this actor spins; do not run it on a robot" in done.stderr


def test_check_refuses_a_mismatched_actor_with_the_difference(tmp_path):
    done = check(write_actor(tmp_path, "onnx", small_mlp(inputs=26)))
    assert done.returncode == 1
    assert "network input size 26 != metadata observation_size 27" in done.stderr


def test_default_config_loads():
    settings = load_settings()
    assert settings.mode == "normal" and settings.safety.stale_after_periods == 3.0


@pytest.mark.parametrize("overrides, key", [
    ({"safety": {"tilt_limit_rad": -1.0}}, "safety.tilt_limit_rad"),
    ({"mode": "ghost"}, "mode"),
    ({"imu": {"mounting_rotation_wxyz": [1.0, 1.0, 0.0, 0.0]}}, "imu.mounting_rotation_wxyz"),
    ({"safety": {"teleop_hold_after_s": 3.0, "teleop_stop_after_s": 2.0}}, "teleop_stop_after_s"),
    ({"safty": {}}, "safty"),
    ({"realtime_cpu_latency_us": -3}, "realtime_cpu_latency_us"),
])
def test_bad_config_fails_naming_the_key(overrides, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_settings(overrides=overrides)
