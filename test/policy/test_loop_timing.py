"""Absolute deadlines: no drift, missed ticks and overruns counted, lockstep period starts."""
import time

import numpy as np

from ascento_policy.loop_timing import DeadlineSchedule, LoopStats, RealtimeLoop, RollingStats
from waiting import wait_until

MS = 1_000_000


def test_deadlines_do_not_drift_with_late_wakeups():
    s = DeadlineSchedule(20 * MS, 1000 * MS)
    served = [s.wake((1000 + 20 * k) * MS + 3 * MS)[0] for k in range(100)]  # always 3 ms late
    assert served == [(1000 + 20 * k) * MS for k in range(100)]
    assert s.missed_ticks == 0 and s.next_deadline_ns == 3000 * MS


def test_a_long_stall_skips_and_counts_deadlines():
    s = DeadlineSchedule(20 * MS, 0)
    s.wake(0)
    assert s.done(25 * MS) is True  # compute ended after the next deadline (20 ms)
    deadline, missed = s.wake(65 * MS)  # deadlines 20 and 40 passed; serve 60
    assert (deadline, missed) == (60 * MS, 2)
    assert s.next_deadline_ns == 80 * MS and s.missed_ticks == 2 and s.overruns == 1


def test_aligned_start_is_a_period_multiple():
    assert DeadlineSchedule.aligned(1_234_567_890, 20 * MS) == 1_240_000_000
    assert DeadlineSchedule.aligned(1_240_000_000, 20 * MS) == 1_240_000_000


def test_lockstep_ticks_only_on_period_starts():
    s = DeadlineSchedule(20 * MS, 0)
    stamps = [5 * MS * k for k in range(13)]  # 200 Hz samples, 0..60 ms
    ticks = [t for t in stamps if s.serve_stamp(t) is not None]
    assert ticks == [0, 20 * MS, 40 * MS, 60 * MS] and s.missed_ticks == 0
    assert s.serve_stamp(60 * MS) is None  # the same period twice is not a new tick
    assert s.serve_stamp(120 * MS) == 2 and s.missed_ticks == 2


def test_rolling_stats_percentiles_over_the_window():
    r = RollingStats(capacity=100)
    for v in range(1000):
        r.add(float(v))
    assert r.count == 1000 and r.max == 999.0
    assert r.percentile(50) == np.percentile(np.arange(900, 1000), 50)


def test_realtime_loop_serves_period_multiples_and_counts_what_it_skips():
    """Not a timing assertion: whatever the machine's load, every tick serves a deadline on
    the period grid, and every deadline between two ticks is counted as missed."""
    stats = LoopStats()
    ticks = []
    loop = RealtimeLoop(0.005, lambda deadline, woke: ticks.append(deadline), stats)
    loop.start()
    # The collector's start-up collection (a heap that holds torch and every earlier test)
    # alone took over 0.5 s on a loaded CI host.
    wait_until(lambda: len(ticks) >= 5)
    loop.stop(timeout_s=30.0)  # a loaded machine can hold the thread mid-tick for a while
    assert not loop._thread.is_alive()
    assert len(ticks) >= 5
    assert all(t % (5 * MS) == 0 for t in ticks)
    gaps = np.diff(ticks) // (5 * MS)
    assert np.all(gaps >= 1)
    assert loop.schedule.missed_ticks == int(np.sum(gaps - 1))
    assert loop.schedule.ticks == len(ticks) == stats.period_error_s.count


def test_inline_loop_hands_the_slack_to_idle_work_and_stops():
    stats = LoopStats()
    ticks, idles = [], []
    loop = RealtimeLoop(0.01, lambda deadline, woke: ticks.append(deadline), stats, guard_s=0.002)
    loop.run(should_stop=lambda: len(ticks) >= 10, idle=lambda timeout_s: (
        idles.append(timeout_s), time.sleep(timeout_s)))
    assert len(ticks) == 10 and idles
    assert all(0 < t < 0.02 for t in idles)  # the first deadline is up to 2 periods away
    assert stats.period_error_s.count == 10 and stats.gc_s.count == 10


def test_rolling_stats_window_is_the_latest_samples_across_the_wrap():
    r = RollingStats(capacity=10)
    for v in range(25):
        r.add(float(v))
    assert sorted(r.values(4)) == [21.0, 22.0, 23.0, 24.0]  # wraps inside the ring
    assert sorted(r.values(7)) == [18.0, 19.0, 20.0, 21.0, 22.0, 23.0, 24.0]
    assert r.percentile(50, window=3) == 23.0
    assert sorted(r.values()) == [float(v) for v in range(15, 25)]


def test_rolling_stats_chronological_order_and_chunk_percentiles():
    r = RollingStats(capacity=10)
    for v in range(7):
        r.add(float(v))
    assert r.chronological().tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    for v in range(7, 25):
        r.add(float(v))
    assert r.chronological().tolist() == [float(v) for v in range(15, 25)]  # across the wrap
    # Chunks of 4 consecutive samples, the last one shorter: 15-18, 19-22, 23-24.
    assert r.chunk_percentiles(100, 4) == [18.0, 22.0, 24.0]
    assert r.chunk_percentiles(0, 4) == [15.0, 19.0, 23.0]


def test_prepare_runs_before_each_deadline_of_the_inline_loop():
    stats = LoopStats()
    events = []
    loop = RealtimeLoop(0.01, lambda deadline, woke: events.append(("tick", deadline)), stats,
                        guard_s=0.002, prepare=lambda: events.append(("prepare", time.monotonic_ns())),
                        prepare_lead_s=0.001)
    loop.run(should_stop=lambda: sum(e[0] == "tick" for e in events) >= 5,
             idle=lambda timeout_s: time.sleep(timeout_s))
    kinds = [e[0] for e in events]
    assert kinds == ["prepare", "tick"] * 5
    # Each rehearsal starts at the earliest 1 ms before the deadline of the tick after it.
    for (_, prepared_ns), (_, deadline_ns) in zip(events[::2], events[1::2]):
        assert deadline_ns - MS <= prepared_ns


def test_late_wakeups_at_or_above_a_tenth_of_the_period_are_kept():
    s = DeadlineSchedule(20 * MS, 0)
    s.wake(1 * MS)                # 1 ms late: not kept
    s.wake(20 * MS + 2 * MS)      # 2 ms: kept
    s.wake(40 * MS + 45 * MS)     # 45 ms late: two deadlines skipped
    assert list(s.late_wakeups) == [(22 * MS, 2 * MS, 0), (85 * MS, 45 * MS, 2)]
    bounded = DeadlineSchedule(20 * MS, 0, late_threshold_ns=0)
    for k in range(DeadlineSchedule.LATE_WAKEUPS_KEPT + 5):
        bounded.wake(k * 20 * MS)
    assert len(bounded.late_wakeups) == DeadlineSchedule.LATE_WAKEUPS_KEPT
    assert bounded.late_wakeups_total == DeadlineSchedule.LATE_WAKEUPS_KEPT + 5
    assert s.late_wakeups_total == 2
    assert bounded.late_wakeups[-1][0] == (DeadlineSchedule.LATE_WAKEUPS_KEPT + 4) * 20 * MS
