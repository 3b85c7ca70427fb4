"""Start the sim node in its own process and drive a scripted client against it over DDS.

The project carries no ros2 launch; this is its small equivalent for the demo, the benchmark and
the cross-process tests. The child always dies with the parent's ``with`` block.
"""
from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SUMMARY_PREFIX = "ascento_sim summary: "


def isolated_ros_environment() -> dict:
    """ROS settings for a private run: keep a chosen domain, else pick one; localhost only."""
    env = {}
    if not os.environ.get("ROS_DOMAIN_ID"):
        env["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(102, 215))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE",
                                                          "LOCALHOST")
    return env


def sim_node_argv(overrides: list[str] | None = None, *, duration_s: float | None = None,
                  extra_args: list[str] | None = None) -> list[str]:
    """The command line of the sim node process (also used by ascento_bringup)."""
    args = [sys.executable, "-m", "ascento_sim_bridge.node"]
    for assignment in overrides or []:
        args += ["--set", assignment]
    if duration_s is not None:
        args += ["--duration", str(duration_s)]
    return args + list(extra_args or [])


class SimProcess:
    """``python -m ascento_sim_bridge.node`` as a child; stderr (logs, summary) to a file."""

    def __init__(self, overrides: list[str] | None = None, *, duration_s: float | None = None,
                 extra_args: list[str] | None = None, env: dict | None = None):
        self.args = sim_node_argv(overrides, duration_s=duration_s, extra_args=extra_args)
        self.env = {**os.environ, **(env or {})}
        self._log = tempfile.NamedTemporaryFile("w+", prefix="ascento_sim_", suffix=".log",
                                                delete=False)
        self.process: subprocess.Popen | None = None

    def __enter__(self) -> "SimProcess":
        self.process = subprocess.Popen(self.args, env=self.env, stdout=self._log,
                                        stderr=subprocess.STDOUT, text=True)
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
        Path(self._log.name).unlink(missing_ok=True)

    def running(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def wait(self, timeout_s: float) -> int:
        return self.process.wait(timeout=timeout_s)

    def stop(self, timeout_s: float = 10.0) -> None:
        if self.process is None or self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(timeout=timeout_s)

    def log(self) -> str:
        self._log.flush()
        return Path(self._log.name).read_text()

    def summary(self) -> dict:
        """The node's exit summary (counters, pacing); empty if it has not printed one."""
        for line in reversed(self.log().splitlines()):
            if line.startswith(SUMMARY_PREFIX):
                return json.loads(line[len(SUMMARY_PREFIX):])
        return {}


def spin_until(executor, done, *, timeout_s: float, sim: SimProcess | None = None) -> bool:
    """Spin until ``done()`` (True), the sim process exits or the wall timeout (False)."""
    deadline = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() > deadline:
            return False
        if sim is not None and not sim.running():
            return bool(done())
        executor.spin_once(timeout_sec=0.05)
    return True
