"""The policy benchmark's stall attribution: late wake-ups matched with CPU steal (pure)."""
import threading
import time

from ascento_policy.bench import StealSampler, attribute_late_wakeups, cpu_steal_s

MS = 1_000_000


def test_missed_ticks_split_by_the_steal_around_each_stall():
    since = 1000 * MS
    # Steal samples every 20 ms; 30 ms of steal counted between 1520 and 1540 ms.
    times = [since + 20 * MS * k for k in range(100)]
    steal = [5.0 + (0.03 if t >= since + 540 * MS else 0.0) for t in times]
    late = [(since - 100 * MS, 40 * MS, 1),      # before the window: ignored
            (since + 545 * MS, 35 * MS, 1),      # stall 510-545 ms: the steal is in it
            (since + 1500 * MS, 25 * MS, 1),     # no steal anywhere near
            (since + 1800 * MS, 3 * MS, 0)]      # late, nothing missed, no steal
    out = attribute_late_wakeups(late, since, times, steal)
    assert out["late_wakeups"] == 3 and out["late_wakeups_with_steal"] == 1
    assert out["missed_ticks_with_steal"] == 1 and out["missed_ticks_without_steal"] == 1
    assert out["steal_sampled"] is True
    rows = {r["t_s"]: r for r in out["worst_late_wakeups"]}
    assert rows[0.545]["steal_ms"] == 30.0 and rows[0.545]["missed"] == 1
    assert rows[1.5]["steal_ms"] == 0.0 and rows[1.8]["late_ms"] == 3.0


def test_without_steal_samples_nothing_is_attributed_and_the_worst_are_kept_in_time_order():
    late = [(k * 10 * MS, (k % 7 + 2) * MS, 0) for k in range(50)]
    out = attribute_late_wakeups(late, 0, [], [], keep=5)
    assert out["steal_sampled"] is False and out["late_wakeups_with_steal"] == 0
    assert out["missed_ticks_without_steal"] == 0
    worst = out["worst_late_wakeups"]
    assert len(worst) == 5 and all(r["late_ms"] == 8.0 for r in worst)
    assert [r["t_s"] for r in worst] == sorted(r["t_s"] for r in worst)
    assert all(r["steal_ms"] is None for r in worst)


def test_cpu_steal_is_read_from_the_stat_file(tmp_path):
    stat = tmp_path / "stat"
    stat.write_text("cpu  10 0 20 300 4 0 1 250 0 0\ncpu0 5 0 10 150 2 0 0 125 0 0\n")
    import os
    assert cpu_steal_s(str(stat)) == 250 / os.sysconf("SC_CLK_TCK")
    stat.write_text("cpu  10 0 20\n")  # an old kernel without the steal field
    assert cpu_steal_s(str(stat)) is None


def test_the_sampler_records_monotonic_times_and_stops():
    values = iter(float(k) for k in range(10_000))
    lock = threading.Lock()

    def read():
        with lock:
            return next(values)

    sampler = StealSampler(period_s=0.005, read=read).start()
    time.sleep(0.1)
    sampler.stop()
    n = len(sampler.times_ns)
    assert n >= 5 and sampler.times_ns == sorted(sampler.times_ns)
    assert sampler.steal_s == sorted(sampler.steal_s)
    time.sleep(0.03)
    assert len(sampler.times_ns) == n  # stopped
