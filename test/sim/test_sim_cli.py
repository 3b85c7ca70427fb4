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


def test_headless_render_writes_an_mp4_that_decodes_to_the_frames(tmp_path):
    from ascento_sim_bridge.render import ffmpeg_executable

    out = tmp_path / "run.mp4"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run([sys.executable, "-m", "ascento_sim_bridge.node", "--duration", "0.4",
                             "--render", str(out), "--render-fps", "10"], env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert out.read_bytes()[4:8] == b"ftyp", "an MP4 container"
    # Decode it back: 0.4 s at 10 fps (+ the first frame) of 480 x 360 RGB.
    decoded = subprocess.run([ffmpeg_executable(), "-loglevel", "error", "-i", str(out),
                              "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                             capture_output=True, timeout=60)
    assert decoded.returncode == 0, decoded.stderr
    frames = np.frombuffer(decoded.stdout, dtype=np.uint8).reshape(-1, 360, 480, 3)
    assert 4 <= len(frames) <= 6
    assert frames[-1].std() > 10, "a real picture, not a blank frame"


def test_mp4_of_odd_sized_frames_is_padded_not_refused(tmp_path):
    from ascento_sim_bridge.render import ffmpeg_executable, write_mp4

    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, size=(35, 47, 3), dtype=np.uint8) for _ in range(3)]
    write_mp4(frames, tmp_path / "odd.mp4", 5.0)
    probe = subprocess.run([ffmpeg_executable(), "-loglevel", "error", "-i",
                            str(tmp_path / "odd.mp4"), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                           capture_output=True, timeout=60)
    assert len(probe.stdout) == 3 * 36 * 48 * 3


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
