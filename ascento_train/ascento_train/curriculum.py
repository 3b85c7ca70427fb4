"""Game-inspired terrain curriculum (paper, after Rudin et al.): pure numpy, no physics."""
from __future__ import annotations

import numpy as np


class Curriculum:
    """Per-env level on its column: up within ``promote_m``, down beyond ``demote_m``; a robot
    that succeeds at the top level moves to a random level (against forgetting).

    ``column_min_levels`` (one per column, [] or None = 0 everywhere) is a floor: an env of a
    column never sits below it, neither at the start, nor after a demotion, nor after the random
    draw at the top, nor after loading levels saved without it. It puts a column's samples on
    its hard rows (the highest single steps) while another column of the same kind keeps the
    whole range."""

    def __init__(self, num_envs: int, num_columns: int, num_levels: int, start_level_max: int,
                 promote_m: float, demote_m: float, rng: np.random.Generator,
                 column_weights: list[float] | None = None,
                 column_min_levels: list[int] | None = None):
        self.num_levels = int(num_levels)
        self.promote_m = float(promote_m)
        self.demote_m = float(demote_m)
        self.rng = rng
        self.start_level_max = int(start_level_max)
        self.columns = column_assignment(num_envs, num_columns, column_weights)
        self.column_min_levels = column_floors(column_min_levels, num_columns, self.num_levels)
        self.env_min_levels = self.column_min_levels[self.columns]
        self.levels = self._floored(rng.integers(0, start_level_max + 1, size=num_envs))
        self.raised_to_floor_on_load = 0
        self.randomized_at_top = 0
        self.reassigned_on_load = 0
        self.resized_on_load: tuple[int, int] | None = None  # (saved, now) env counts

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
        floors = self.env_min_levels[env_ids]
        levels = np.where(down, np.maximum(levels - 1, floors), levels)
        n_top = int(at_top.sum())
        if n_top:
            levels[at_top] = self.rng.integers(floors[at_top], self.num_levels)
            self.randomized_at_top += n_top
        self.levels[env_ids] = levels

    def episode_levels(self, env_ids: np.ndarray, eligible: np.ndarray,
                       replay_fraction: float) -> tuple[np.ndarray, np.ndarray]:
        """Levels to play for the episodes starting now at ``env_ids``, and which of them are
        replays: each env plays its own level, except that an ``eligible`` env above its floor
        plays, with probability ``replay_fraction``, a level drawn uniformly from [its floor,
        its level - 1]. Why: the curriculum leaves the easy rows behind (v25's stairs envs sat
        at 19-30 cm steps, and it climbs 14 cm less often than 18-22 cm). A replay's outcome
        says nothing about the env's own level, so it must not go to ``update``."""
        env_ids = np.asarray(env_ids, dtype=np.int64)
        levels = self.levels[env_ids].copy()
        replay = np.zeros(env_ids.size, dtype=bool)
        if replay_fraction <= 0.0 or env_ids.size == 0:
            return levels, replay
        floors = self.env_min_levels[env_ids]
        replay = np.asarray(eligible, dtype=bool) & (levels > floors) \
            & (self.rng.random(env_ids.size) < replay_fraction)
        if replay.any():
            levels[replay] = self.rng.integers(floors[replay], levels[replay])
        return levels, replay

    def _floored(self, levels: np.ndarray) -> np.ndarray:
        return np.maximum(levels, self.env_min_levels)

    def mean_level(self, num_columns: int) -> np.ndarray:
        return np.array([self.levels[self.columns == c].mean() if np.any(self.columns == c)
                         else np.nan for c in range(num_columns)])

    def state_dict(self) -> dict:
        return {"levels": self.levels.tolist(), "columns": self.columns.tolist(),
                "randomized_at_top": self.randomized_at_top}

    def load_state_dict(self, state: dict) -> None:
        levels = np.asarray(state["levels"], dtype=np.int64)
        saved_columns = np.asarray(state.get("columns", self.columns), dtype=np.int64)
        self.randomized_at_top = int(state.get("randomized_at_top", 0))
        self.resized_on_load = None
        self.reassigned_on_load = 0
        levels = np.minimum(levels, self.num_levels - 1)
        if levels.shape != self.levels.shape:
            self.levels = self._raise_to_floor(self._levels_drawn_from(levels, saved_columns))
            self.resized_on_load = (int(levels.size), int(self.levels.size))
            return
        # An env whose column changed (other column weights) takes a level from the saved
        # levels of its new column: a level earned on a slope says nothing about a step, and
        # restarting it at the easiest levels would pull the column's level down for hundreds
        # of iterations (runs/a11: 336 of 512 envs moved, the other columns fell from 7-8 to 4).
        moved = saved_columns != self.columns
        self.reassigned_on_load = int(moved.sum())
        drawn = self._levels_drawn_from(levels, saved_columns)
        levels[moved] = drawn[moved]
        self.levels = self._raise_to_floor(levels)

    def _raise_to_floor(self, levels: np.ndarray) -> np.ndarray:
        """Saved levels under a floor added since (counted, so the resume can say so)."""
        raised = levels < self.env_min_levels
        self.raised_to_floor_on_load = int(raised.sum())
        return self._floored(levels)

    def _levels_drawn_from(self, saved_levels: np.ndarray, saved_columns: np.ndarray) -> np.ndarray:
        """Each env draws its level from the saved levels of its own column, so that every
        column keeps its level spread (used for a resume with more or fewer envs, and for the
        envs that other column weights moved); a column the checkpoint had no env on starts
        afresh."""
        levels = self.rng.integers(0, self.start_level_max + 1, size=self.columns.size)
        for c in np.unique(self.columns):
            pool = saved_levels[saved_columns == c]
            mine = np.flatnonzero(self.columns == c)
            if pool.size:
                levels[mine] = self.rng.choice(pool, size=mine.size)
        return levels


def column_floors(min_levels: list[int] | None, num_columns: int, num_levels: int) -> np.ndarray:
    """The level floor of each column ([] or None: 0 everywhere)."""
    if not min_levels:
        return np.zeros(num_columns, dtype=np.int64)
    floors = np.asarray(min_levels, dtype=np.int64)
    if floors.shape != (num_columns,) or np.any(floors < 0) or np.any(floors >= num_levels):
        raise ValueError(f"column min levels {min_levels} do not fit {num_columns} columns of "
                         f"{num_levels} levels")
    return floors


def column_assignment(num_envs: int, num_columns: int,
                      weights: list[float] | None = None) -> np.ndarray:
    """Column of each env. Without weights, env i is on column i % num_columns (paper: spread
    evenly); with weights, each column gets its share (largest remainders), interleaved so that
    any prefix of the envs is spread like the whole."""
    if not weights:
        return np.arange(num_envs) % num_columns
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (num_columns,) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError(f"column weights {weights} do not fit {num_columns} columns")
    share = w / w.sum() * num_envs
    counts = np.floor(share).astype(np.int64)
    counts[np.argsort(-(share - counts), kind="stable")[:num_envs - counts.sum()]] += 1
    # Interleave: env order by the fractional position of each column's k-th member.
    keys = np.concatenate([(np.arange(n) + 0.5) / n for n in counts if n])
    cols = np.concatenate([np.full(n, c) for c, n in enumerate(counts) if n])
    return cols[np.argsort(keys, kind="stable")]
