"""The training log's per-column statistics: success and falls over full episodes, fall causes."""
import numpy as np
import pytest

from ascento_train.env import TERMINATION_CAUSES
from ascento_train.train import RunStats


def episodes(columns, causes, full=None):
    n = len(columns)
    causes = np.array(causes)
    return {"length_s": np.full(n, 6.0), "full": np.ones(n, bool) if full is None else np.array(full),
            "column": np.array(columns), "success": causes < 0, "fell": causes >= 0,
            "cause": causes, "sums": {"position": np.zeros(n)},
            "yaw_rate_abs_mean_rad_s": np.zeros(n)}


def test_fall_causes_are_shares_of_the_columns_episodes():
    stats = RunStats(num_columns=3, window=4)
    base, tilt = TERMINATION_CAUSES.index("base_contact"), TERMINATION_CAUSES.index("tilt")
    stats.add(episodes([0, 0, 1, 1, 2], [base, -1, tilt, -1, base]))
    shares = stats.fall_causes([0, 1])
    assert shares["base_contact"] == pytest.approx(0.25) and shares["tilt"] == pytest.approx(0.25)
    assert sum(shares.values()) == pytest.approx(0.5)  # two falls in four episodes
    assert set(shares) == set(TERMINATION_CAUSES)
    # The window keeps the last 4 episodes per column.
    stats.add(episodes([0] * 4, [-1] * 4))
    assert stats.fall_causes([0])["base_contact"] == 0.0
    assert stats.fall_causes([2])["base_contact"] == 1.0
    assert RunStats(num_columns=2).fall_causes([0, 1]) == {}


def test_fall_fraction_counts_only_full_length_episodes():
    """A resumed run's first iteration ends the episodes its randomized start cut short, nearly
    all on time-outs: they must not pull the logged fall fraction toward 0."""
    stats = RunStats(num_columns=1)
    tilt = TERMINATION_CAUSES.index("tilt")
    stats.add(episodes([0] * 4, [-1, -1, -1, -1], full=[False] * 4))
    assert stats.falls == []  # no full-length episode yet: the log writes NaN
    stats.add(episodes([0] * 4, [tilt, -1, tilt, -1], full=[True, True, False, False]))
    assert np.mean(stats.falls) == pytest.approx(0.5)


def test_mean_episode_sums_per_term_over_the_window():
    stats = RunStats(num_columns=1, window=1)  # keeps the last 4 episodes' sums
    batch = episodes([0, 0], [-1, -1])
    batch["sums"] = {"position": np.array([2.0, 4.0]), "approach_speed": np.array([-1.0, 0.0])}
    stats.add(batch)
    assert stats.mean_episode_sums() == {"position": 3.0, "approach_speed": -0.5}
    batch["sums"] = {"position": np.array([10.0, 10.0, 10.0]), "approach_speed": np.zeros(3)}
    batch.update({k: np.concatenate([v, v[:1]]) for k, v in batch.items() if k != "sums"})
    stats.add(batch)
    assert stats.mean_episode_sums()["position"] == pytest.approx((4.0 + 30.0) / 4)
    assert RunStats(num_columns=1).mean_episode_sums() == {}
