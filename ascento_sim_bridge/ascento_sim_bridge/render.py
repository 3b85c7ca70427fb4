"""Headless frames of the simulated robot for reports: a PNG contact sheet, a GIF or an MP4.

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` when it first loads its renderer, so the
backend is chosen before (``probe_gl_backend`` tries each in a child process); here EGL works and
OSMesa is not installed. MP4 (H.264) is encoded by an ``ffmpeg`` executable: the one on PATH
(apt's, on the robot computer) or else the static build of the pinned ``imageio-ffmpeg`` wheel;
GIF and PNG need only Pillow.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

GL_BACKENDS = ("egl", "osmesa")
FORMATS = (".png", ".gif", ".mp4")

_PROBE = """
import mujoco
model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="1"/></worldbody></mujoco>')
data = mujoco.MjData(model)
mujoco.mj_forward(model, data)
renderer = mujoco.Renderer(model, 16, 16)
renderer.update_scene(data)
assert renderer.render().shape == (16, 16, 3)
"""


class RenderError(RuntimeError):
    pass


def probe_gl_backend() -> str:
    """The first MUJOCO_GL backend that renders here (each tried in a child process)."""
    tried = []
    for backend in GL_BACKENDS:
        env = {**os.environ, "MUJOCO_GL": backend}
        result = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                                text=True, timeout=60)
        if result.returncode == 0:
            return backend
        tried.append(f"{backend}: {result.stderr.strip().splitlines()[-1:] or ['failed']}")
    raise RenderError("no MuJoCo GL backend renders here; tried " + "; ".join(tried))


def ffmpeg_executable() -> str | None:
    """``ffmpeg`` on PATH, else the pinned imageio-ffmpeg wheel's static build, else None."""
    found = shutil.which("ffmpeg")
    if found:
        return found
    try:
        import imageio_ffmpeg
        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return None


def check_output_path(path: str | Path) -> Path:
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise RenderError(f"render output {path}: use one of {list(FORMATS)}")
    if path.suffix.lower() == ".mp4" and ffmpeg_executable() is None:
        raise RenderError(f"render output {path}: MP4 needs ffmpeg (not on PATH, and the "
                          f"imageio-ffmpeg package is not installed); write a .gif or .png "
                          f"instead")
    return path


def write_mp4(frames: list[np.ndarray], path: Path, fps: float) -> None:
    """H.264 (yuv420p, plays everywhere) from RGB frames, piped raw into ffmpeg."""
    height, width, _ = frames[0].shape
    # yuv420p needs even sizes: pad with the last row/column rather than rescale.
    pad_h, pad_w = height % 2, width % 2
    command = [ffmpeg_executable(), "-y", "-loglevel", "error", "-f", "rawvideo",
               "-pix_fmt", "rgb24", "-s", f"{width + pad_w}x{height + pad_h}",
               "-framerate", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264",
               "-pix_fmt", "yuv420p", "-movflags", "+faststart", str(path)]
    process = subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for frame in frames:
            if pad_h or pad_w:
                frame = np.pad(frame, ((0, pad_h), (0, pad_w), (0, 0)), mode="edge")
            process.stdin.write(np.ascontiguousarray(frame, dtype=np.uint8).tobytes())
        process.stdin.close()
    except BrokenPipeError:
        pass  # ffmpeg stopped early: its exit code and stderr say why
    stderr = process.stderr.read().decode(errors="replace")
    if process.wait() != 0:
        raise RenderError(f"ffmpeg failed writing {path}: {stderr.strip()}")


class FrameRecorder:
    """Renders the tracking camera every 1/fps of sim time; ``finish()`` writes the file."""

    def __init__(self, model, output: str | Path, *, fps: float = 25.0, width: int = 480,
                 height: int = 360, camera: str = "track", sheet_columns: int = 5,
                 sheet_frames: int = 10):
        import mujoco

        self.output = check_output_path(output)
        self.fps = fps
        self.camera = camera
        self.sheet_columns = sheet_columns
        self.sheet_frames = sheet_frames
        try:
            self.renderer = mujoco.Renderer(model, height, width)
        except Exception as error:  # the GL backend failed to start: say which
            raise RenderError(f"MuJoCo renderer failed with MUJOCO_GL="
                              f"{os.environ.get('MUJOCO_GL', '<unset>')}: {error}") from error
        self.frames: list[np.ndarray] = []
        self.frame_times_s: list[float] = []
        self._next_s = 0.0

    def capture(self, sim) -> None:
        """Frame hook of the sim node (after each control period)."""
        if sim.time_s + 1e-9 < self._next_s:
            return
        self._next_s = sim.time_s + 1.0 / self.fps
        self.renderer.update_scene(sim.data, camera=self.camera)
        self.frames.append(self.renderer.render().copy())
        self.frame_times_s.append(sim.time_s)

    def finish(self) -> Path | None:
        if not self.frames:
            return None
        suffix = self.output.suffix.lower()
        self.output.parent.mkdir(parents=True, exist_ok=True)
        from PIL import Image

        if suffix == ".png":
            Image.fromarray(self.contact_sheet()).save(self.output)
        elif suffix == ".gif":
            images = [Image.fromarray(f) for f in self.frames]
            images[0].save(self.output, save_all=True, append_images=images[1:],
                           duration=int(1000 / self.fps), loop=0)
        else:
            write_mp4(self.frames, self.output, self.fps)
        return self.output

    def contact_sheet(self) -> np.ndarray:
        """Evenly spaced frames over the run in a grid (a still picture of the motion)."""
        count = min(self.sheet_frames, len(self.frames))
        picks = np.linspace(0, len(self.frames) - 1, count).round().astype(int)
        tiles = [self.frames[i] for i in picks]
        columns = min(self.sheet_columns, count)
        rows = -(-count // columns)
        height, width, _ = tiles[0].shape
        sheet = np.full((rows * height, columns * width, 3), 255, dtype=np.uint8)
        for slot, tile in enumerate(tiles):
            r, c = divmod(slot, columns)
            sheet[r * height:(r + 1) * height, c * width:(c + 1) * width] = tile
        return sheet
