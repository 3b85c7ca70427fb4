"""``ascento bringup sim`` starts the stack and stops it cleanly, in order, on SIGINT."""
import signal
import subprocess
import sys
import time

import pytest

from test_demo_ros import POLICY_SIGINT_CODES, stopped_children

pytestmark = pytest.mark.timeout(120)


def test_bringup_sim_stops_cleanly_on_sigint(untrained_actor):
    process = subprocess.Popen(
        [sys.executable, "-m", "ascento_core.cli", "bringup", "sim", "--actor",
         str(untrained_actor), "--lockstep", "--no-teleop", "--auto-start"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    deadline = time.monotonic() + 60
    try:
        while not any("[policy]" in line and "STAND_UP" in line for line in lines):
            assert time.monotonic() < deadline, "".join(lines)
            line = process.stdout.readline()
            assert line or process.poll() is None, "".join(lines)
            lines.append(line)
        process.send_signal(signal.SIGINT)
        out, _ = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    out = "".join(lines) + out
    assert "[bringup] stopping: SIGINT received" in out
    assert "clock_mode=lockstep" in out and "--sim-time" in out
    assert out.index("ascento_policy summary") < out.index("ascento_sim summary"), out
    stopped = stopped_children(out)
    assert set(stopped) == {"sim", "policy"}
    assert all(how == "SIGINT" for _, how in stopped.values()), out
    assert stopped["sim"][0] == 0 and stopped["policy"][0] in POLICY_SIGINT_CODES, out
    assert "Exception in '" not in out, out
    # clean = every child ended with 0
    assert process.returncode == (0 if all(code == 0 for code, _ in stopped.values()) else 1)
