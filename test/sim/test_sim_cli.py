"""The sim's command-line tools: headless rendering and the benchmark's JSON."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest


def test_headless_render_writes_a_png_contact_sheet(tmp_path):
    from PIL import Image

    out = tmp_path / "frames.png"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run([sys.executable, "-m", "ascento_sim_bridge.node", "--duration", "0.4",
                             "--render", str(out), "--render-fps", "10"], env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    image = np.asarray(Image.open(out))
    assert image.ndim == 3 and image.shape[0] >= 100
    assert image.std() > 10, "a real picture, not a blank frame"


def test_unsupported_render_format_fails_before_running(tmp_path):
    result = subprocess.run([sys.executable, "-m", "ascento_sim_bridge.node", "--render",
                             str(tmp_path / "x.avi")], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "x.avi" in result.stderr


@pytest.mark.ros
@pytest.mark.timeout(120)
def test_bench_sim_prints_one_json_object_with_the_figures():
    result = subprocess.run([sys.executable, "-m", "ascento_core.cli", "bench", "sim", "--json",
                             "--seconds", "1", "--realtime-seconds", "1"],
                            capture_output=True, text=True, timeout=110)
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout.strip().splitlines()[-1])
    assert figures["lockstep_rtf"] > 1.0
    assert figures["lockstep_timeouts"] == 0
    assert 0.0 <= abs(figures["realtime_period_error_ms_p99"]) < 1000.0
