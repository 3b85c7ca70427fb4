"""The sim's command-line tools: headless rendering and the benchmark's JSON."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest


def _render_headless(out):
    """0.4 s of the sim node at 10 frames per second into ``out``."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run([sys.executable, "-m", "ascento_sim_bridge.node", "--duration", "0.4",
                             "--render", str(out), "--render-fps", "10"], env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return out


def test_headless_render_writes_a_png_contact_sheet(tmp_path):
    from PIL import Image

    out = _render_headless(tmp_path / "frames.png")
    image = np.asarray(Image.open(out))
    assert image.ndim == 3 and image.shape[0] >= 100
    assert image.std() > 10, "a real picture, not a blank frame"


def test_headless_render_writes_an_mp4_that_decodes_to_the_frames(tmp_path):
    from ascento_sim_bridge.render import ffmpeg_executable

    out = _render_headless(tmp_path / "run.mp4")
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
    # The default asks for a 0 us CPU latency and also measures the system's idle states.
    assert figures["cpu_latency_us"] == 0
    assert figures["cpu_latency_request"] == "held 0 us" or \
        figures["cpu_latency_request"].startswith("refused: ")
    assert figures["lockstep_rtf_cpu_idle_default"] > 1.0


@pytest.mark.parametrize("bench", ["sim", "policy"])
def test_bench_refuses_a_bad_cpu_latency_naming_the_option(bench):
    result = subprocess.run([sys.executable, "-m", "ascento_core.cli", "bench", bench,
                             "--cpu-latency-us", "-3"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "--cpu-latency-us must be -1" in result.stderr


def _display_in_use(number: int) -> bool:
    """A display whose lock names a live process. A killed server leaves its lock and socket
    behind; Xvfb itself replaces a lock whose process is gone."""
    lock = f"/tmp/.X{number}-lock"
    try:
        pid = int(open(lock).read().strip())
    except FileNotFoundError:
        return os.path.exists(f"/tmp/.X11-unix/X{number}")
    except (OSError, ValueError):
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def _start_xvfb():
    import shutil
    import time

    if shutil.which("Xvfb") is None:
        pytest.skip("no Xvfb here (Debian: apt install xvfb): the interactive viewer needs an X "
                    "display")
    for number in range(140, 160):
        if _display_in_use(number):
            continue
        server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "1024x768x24",
                                   "-nolisten", "tcp"], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        for _ in range(100):
            if os.path.exists(f"/tmp/.X11-unix/X{number}"):
                return server, f":{number}"
            if server.poll() is not None:
                break
            time.sleep(0.05)
        server.kill()
    pytest.skip("Xvfb did not start")


@pytest.mark.timeout(180)
def test_interactive_viewer_opens_draws_the_robot_and_closes_cleanly(tmp_path):
    from ascento_sim_bridge.render import ffmpeg_executable

    server, display = _start_xvfb()
    try:
        env = {**os.environ, "DISPLAY": display}
        env.pop("MUJOCO_GL", None)  # the viewer opens its own GLFW window
        sim = subprocess.Popen([sys.executable, "-m", "ascento_sim_bridge.node", "--duration",
                                "6", "--viewer"], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
        shot = tmp_path / "screen.png"
        import time
        deadline = time.monotonic() + 60
        picture = None
        while time.monotonic() < deadline and sim.poll() is None:
            time.sleep(1.0)
            grab = subprocess.run([ffmpeg_executable(), "-loglevel", "error", "-y", "-f",
                                   "x11grab", "-video_size", "1024x768", "-i", display,
                                   "-frames:v", "1", str(shot)], capture_output=True, timeout=30)
            if grab.returncode == 0:
                from PIL import Image
                picture = np.asarray(Image.open(shot).convert("RGB"))
                if picture.std() > 20:  # the window with its scene, not the empty root window
                    break
        _, stderr = sim.communicate(timeout=60)
        assert sim.returncode == 0, stderr[-3000:]
        assert picture is not None and picture.std() > 20, "the viewer window never appeared"
    finally:
        server.terminate()  # SIGTERM: Xvfb removes its lock and socket (SIGKILL leaves them)
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
