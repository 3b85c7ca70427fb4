"""``ascento demo`` end to end against an untrained exported actor (the mechanics, not success),
the fallback when no actor is shipped, a bad actor folder."""
import os
import re
import subprocess
import sys

import pytest

from ascento_core.paths import models_dir

pytestmark = pytest.mark.timeout(120)


# SIGINT ends the policy node with 0: a KeyboardInterrupt inside a tick, or the RuntimeError that
# rclpy's EventsExecutor raises from spin_once when the context is shut down inside it, is the
# stop itself (ascento_core.callback_guard), not an error.
POLICY_SIGINT_CODES = (0,)


def stopped_children(out: str) -> dict:
    """``[bringup] stopped: NAME CODE (HOW), ...`` -> {name: (code, how)}."""
    line = next(line for line in out.splitlines() if line.startswith("[bringup] stopped: "))
    return {name: (int(code), how) for name, code, how in
            re.findall(r"(\w+) (-?\d+) \(([^)]+)\)", line.split(": ", 1)[1])}


def ascento(*args, env=None, timeout=90):
    return subprocess.run([sys.executable, "-m", "ascento_core.cli", *args],
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})})


def test_demo_runs_its_whole_sequence_and_prints_the_table(untrained_actor):
    run = ascento("demo", "--actor", str(untrained_actor), "--render", "none",
                  "--set", "demo.hold_s=1", "--set", "demo.climb_s=2",
                  "--set", "demo.end_on_fall=false")
    out = run.stdout + run.stderr
    lines = out.splitlines()
    assert any(re.match(r"\[demo\] +t s phase +x m +z m pitch deg +yaw deg policy state +to goal m", line)
               for line in lines), out
    rows = [line.split()[1:] for line in lines
            if re.match(r"\[demo\] +\d+\.\d (hold|climb|done) ", line)]
    times = [float(r[0]) for r in rows]
    # one row per 0.5 s of sequence time, which starts when the policy is RUNNING
    assert times == pytest.approx([0.5 * k for k in range(7)]), out
    assert [r[1] for r in rows] == ["hold"] * 2 + ["climb"] * 4 + ["done"], out
    assert "sim/reset (respawn upright)" in out and "policy/start: STAND_UP" in out
    # the policy ran: its states reach the table
    assert {r[6] for r in rows} & {"RUNNING", "DAMPING", "STAND_UP"}, out
    assert "stair mode on" in out
    result = [line for line in lines if "demo result:" in line]
    assert len(result) == 1 and "ended: sequence complete" in result[0], out
    assert ("SUCCESS" in result[0]) == (run.returncode == 0), out
    assert run.returncode in (0, 1), out
    # the stack was stopped in order: policy (10) before the sim (90), both cleanly
    assert out.index("ascento_policy summary") < out.index("ascento_sim summary"), out
    stopped = stopped_children(out)
    assert stopped["demo"] == (run.returncode, "exited"), out
    assert stopped["sim"] == (0, "SIGINT"), out
    # The policy ends on SIGINT; its exit code is its own (see policy_clean_exit_codes).
    assert stopped["policy"][1] == "SIGINT" and stopped["policy"][0] in POLICY_SIGINT_CODES, out
    # No KeyboardInterrupt raised inside a callback reaches the executor (logged FATAL there).
    assert "Exception in '" not in out, out
    assert "lockstep_timeouts\": 0" in out, out


def test_demo_without_a_shipped_actor_falls_back_to_the_scripted_demo(tmp_path):
    (tmp_path / "ascento").symlink_to(models_dir() / "ascento")
    run = ascento("demo", "--seconds", "1", "--render", "none",
                  env={"ASCENTO_MODELS_DIR": str(tmp_path)})
    out = run.stdout + run.stderr
    assert "falling back to the scripted balance demo" in out, out
    assert "scripted balance client over DDS" in out, out
    assert ("stayed upright" in out) == (run.returncode == 0), out


def test_demo_with_a_bad_actor_folder_says_so(tmp_path, capsys):
    import argparse

    from ascento_bringup.cli import add_demo_parser

    parser = argparse.ArgumentParser()
    add_demo_parser(parser.add_subparsers())
    args = parser.parse_args(["demo", "--actor", str(tmp_path), "--render", "none"])
    assert args.func(args) == 2
    assert "no metadata.json" in capsys.readouterr().out
