"""The learning curve of a run (``progress.csv``) as a small CSV + PNG for a shipped actor."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ascento_train.evaluate import encode_png

COLORS = [(40, 110, 200), (90, 160, 230), (230, 120, 30), (60, 170, 80), (170, 60, 160),
          (120, 120, 120), (200, 40, 40)]


def read_progress(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) if v not in ("", "nan") else np.nan for v in r] for r in body])
    return header, data


def write_learning_curve(progress_csv: Path, out_dir: Path, every: int = 10) -> dict:
    """``training_curve.csv`` (every N-th iteration: steps, wall time, success and level per
    column, fall fraction, mean |yaw rate| where logged) and ``training_curve.png`` (success per column vs env steps)."""
    header, data = read_progress(progress_csv)
    keep = [i for i, h in enumerate(header) if h in ("iteration", "env_steps", "wall_time_s",
                                                     "mean_reward_per_step", "fall_fraction",
                                                     "episode_length_s", "pos_bias_active",
                                                     "yaw_rate_abs_mean_rad_s")
            or h.startswith("success_") or h.startswith("level_")]
    rows = data[::every]
    if len(data) and (len(data) - 1) % every:
        rows = np.vstack([rows, data[-1:]])
    out_dir = Path(out_dir)
    with open(out_dir / "training_curve.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([header[i] for i in keep])
        for r in rows:
            w.writerow([("%.6g" % r[i]) for i in keep])
    success_cols = [i for i, h in enumerate(header) if h.startswith("success_")]
    series = [data[:, i] for i in success_cols] + [1.0 - data[:, header.index("fall_fraction")]]
    write_png_lines(out_dir / "training_curve.png", data[:, header.index("env_steps")], series)
    return {"iterations": int(data[-1, 0]) if len(data) else 0,
            "legend": [header[i] for i in success_cols] + ["1 - fall_fraction"]}


def write_png_lines(path: Path, x: np.ndarray, series: list[np.ndarray], width=720, height=360):
    Path(path).write_bytes(encode_png(render_lines(x, series, width, height)))


def render_lines(x: np.ndarray, series: list[np.ndarray], width=720, height=360) -> np.ndarray:
    """An RGB image (height, width, 3) of each series in [0, 1] over ``x``. A NaN (an iteration
    that logged no finished episode, such as the first of a resumed run) leaves a gap in its
    line instead of a drop to 0."""
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    m = 30
    img[height - m, m:width - m] = 0
    img[m:height - m, m] = 0
    for frac in (0.25, 0.5, 0.75, 1.0):
        img[int(height - m - frac * (height - 2 * m)), m:width - m:4] = 180
    if len(x) > 1:
        x0, x1 = float(np.nanmin(x)), float(np.nanmax(x))
        px = (m + (x - x0) / max(x1 - x0, 1e-9) * (width - 2 * m - 1)).astype(int)
        for k, y in enumerate(series):
            color = COLORS[k % len(COLORS)]
            y = np.asarray(y, dtype=np.float64)
            missing = np.isnan(y)
            y = np.clip(np.where(missing, 0.0, y), 0.0, 1.0)
            py = (height - m - y * (height - 2 * m)).astype(int)
            for i in range(len(px) - 1):
                if missing[i] or missing[i + 1]:
                    continue
                n = max(abs(px[i + 1] - px[i]), abs(py[i + 1] - py[i]), 1)
                xs = np.linspace(px[i], px[i + 1], n + 1).astype(int)
                ys = np.linspace(py[i], py[i + 1], n + 1).astype(int)
                img[ys, xs] = color
    return img
