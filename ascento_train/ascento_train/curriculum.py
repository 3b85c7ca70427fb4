"""Game-inspired terrain curriculum (paper, after Rudin et al.): pure numpy, no physics."""
from __future__ import annotations

import numpy as np


class Curriculum:
    """Per-env level on its column: up within ``promote_m``, down beyond ``demote_m``; a robot
    that succeeds at the top level moves to a random level (against forgetting)."""

    def __init__(self, num_envs: int, num_columns: int, num_levels: int, start_level_max: int,
                 promote_m: float, demote_m: float, rng: np.random.Generator):
        self.num_levels = int(num_levels)
        self.promote_m = float(promote_m)
        self.demote_m = float(demote_m)
        self.rng = rng
        # Spread evenly over the columns (paper: equally distributed among terrain types).
        self.columns = np.arange(num_envs) % num_columns
        self.levels = rng.integers(0, start_level_max + 1, size=num_envs)
        self.randomized_at_top = 0

    def update(self, env_ids: np.ndarray, final_distance_m: np.ndarray) -> None:
        env_ids = np.asarray(env_ids, dtype=np.int64)
        if env_ids.size == 0:
            return
        d = np.asarray(final_distance_m)
        up = d < self.promote_m
        down = d > self.demote_m
        levels = self.levels[env_ids]
        at_top = up & (levels >= self.num_levels - 1)
        levels = np.where(up & ~at_top, levels + 1, levels)
        levels = np.where(down, np.maximum(levels - 1, 0), levels)
        n_top = int(at_top.sum())
        if n_top:
            levels[at_top] = self.rng.integers(0, self.num_levels, size=n_top)
            self.randomized_at_top += n_top
        self.levels[env_ids] = levels

    def mean_level(self, num_columns: int) -> np.ndarray:
        return np.array([self.levels[self.columns == c].mean() if np.any(self.columns == c)
                         else np.nan for c in range(num_columns)])

    def state_dict(self) -> dict:
        return {"levels": self.levels.tolist(), "columns": self.columns.tolist(),
                "randomized_at_top": self.randomized_at_top}

    def load_state_dict(self, state: dict) -> None:
        levels = np.asarray(state["levels"], dtype=np.int64)
        if levels.shape != self.levels.shape:
            return  # different env count: keep fresh levels (logged by the caller)
        self.levels = np.minimum(levels, self.num_levels - 1)
        self.randomized_at_top = int(state.get("randomized_at_top", 0))
