"""The policy benchmark's stall attribution: late wake-ups matched with CPU steal and with the
kernel's memory-management threads (pure parts, and the sampler on this machine)."""
import os
import threading
import time

from ascento_policy.bench import (MachineSampler, attribute_late_wakeups, cpu_steal_s,
                                  delta_ms_between, memory_management_threads,
                                  probe_gap_ms_overlapping, thread_cpu_s)
from ascento_policy.stall_probe import parse_probe_output, run_probe
from waiting import wait_until

MS = 1_000_000


def test_missed_ticks_split_by_steal_machine_stall_kernel_memory_work_and_none():
    since = 1000 * MS
    times = [since + 20 * MS * k for k in range(200)]  # samples every 20 ms
    # 30 ms of steal counted between 520 and 540 ms; kdamond ran 40 ms between 1000 and 1020.
    counters = {"cpu_steal": [5.0 + (0.03 if t >= since + 540 * MS else 0.0) for t in times],
                "kdamond.0": [1.0 + (0.04 if t >= since + 1020 * MS else 0.0) for t in times]}
    probe_gaps = [(since + 2210 * MS, 45 * MS)]  # the probe process slept 2165-2210 ms
    late = [(since - 100 * MS, 40 * MS, 1),      # before the window: ignored
            (since + 545 * MS, 35 * MS, 1),      # stall 510-545 ms: the steal is in it
            (since + 1030 * MS, 25 * MS, 1),     # stall 1005-1030 ms: kdamond ran
            (since + 1500 * MS, 25 * MS, 2),     # nothing near
            (since + 1800 * MS, 3 * MS, 0),      # late, nothing missed
            (since + 2200 * MS, 41 * MS, 2)]     # inside the probe's gap: the machine
    out = attribute_late_wakeups(late, since, times, counters, probe_gaps)
    assert out["late_wakeups"] == 5
    assert [out[f"missed_ticks_{c}"] for c in ("steal", "machine_stall", "kernel_memory_work",
                                               "unexplained")] == [1, 2, 1, 2]
    assert [out[f"late_wakeups_{c}"] for c in ("steal", "machine_stall", "kernel_memory_work",
                                               "unexplained")] == [1, 1, 1, 2]
    rows = {r["t_s"]: r for r in out["worst_late_wakeups"]}
    assert rows[0.545]["steal_ms"] == 30.0 and rows[0.545]["kernel_ms"] == {}
    assert rows[1.03]["steal_ms"] == 0.0 and rows[1.03]["kernel_ms"] == {"kdamond.0": 40.0}
    assert rows[1.5]["kernel_ms"] == {} and rows[1.5]["probe_gap_ms"] == 0
    assert rows[2.2]["probe_gap_ms"] == 45.0 and rows[1.8]["late_ms"] == 3.0
    assert out["sampled"] is True


def test_probe_gaps_overlap_within_a_slack():
    gaps = [(100 * MS, 30 * MS), (500 * MS, 10 * MS)]   # 70-100 ms and 490-500 ms
    assert probe_gap_ms_overlapping(gaps, 90 * MS, 95 * MS) == 30.0
    assert probe_gap_ms_overlapping(gaps, 103 * MS, 110 * MS) == 30.0   # within 5 ms
    assert probe_gap_ms_overlapping(gaps, 110 * MS, 120 * MS) == 0
    assert probe_gap_ms_overlapping(gaps, 0, 1000 * MS) == 30.0        # the longest


def test_without_samples_nothing_is_attributed_and_the_worst_are_kept_in_time_order():
    late = [(k * 10 * MS, (k % 7 + 2) * MS, 0) for k in range(50)]
    out = attribute_late_wakeups(late, 0, [], {"cpu_steal": []}, keep=5)
    assert out["sampled"] is False and out["late_wakeups_steal"] == 0
    assert out["late_wakeups_unexplained"] == 50
    worst = out["worst_late_wakeups"]
    assert len(worst) == 5 and all(r["late_ms"] == 8.0 for r in worst)
    assert [r["t_s"] for r in worst] == sorted(r["t_s"] for r in worst)
    assert all(r["steal_ms"] is None for r in worst)


def test_counter_growth_between_two_times_uses_the_samples_around_them():
    times = [0, 20 * MS, 40 * MS, 60 * MS]
    steal = [1.0, 1.0, 1.02, 1.03]
    assert delta_ms_between(times, steal, 25 * MS, 35 * MS) == 20.0   # samples 20 -> 40 ms
    assert delta_ms_between(times, steal, 0, 100 * MS) == 30.0        # the whole record
    assert delta_ms_between(times, steal, 0, 10 * MS) == 0.0
    assert delta_ms_between(times[:1], steal[:1], 0, 10 * MS) is None


def test_cpu_steal_and_thread_times_are_read_from_proc(tmp_path):
    stat = tmp_path / "stat"
    stat.write_text("cpu  10 0 20 300 4 0 1 250 0 0\ncpu0 5 0 10 150 2 0 0 125 0 0\n")
    assert cpu_steal_s(str(stat)) == 250 / os.sysconf("SC_CLK_TCK")
    stat.write_text("cpu  10 0 20\n")  # an old kernel without the steal field
    assert cpu_steal_s(str(stat)) is None
    (tmp_path / "42").mkdir()
    # comm may hold spaces and parentheses: fields are counted after the last ")"
    (tmp_path / "42" / "stat").write_text("42 (kd (x) 1) S 2 0 0 0 -1 0 0 0 0 0 7 30 0 0\n")
    (tmp_path / "42" / "comm").write_text("kdamond.0\n")
    (tmp_path / "43").mkdir()
    (tmp_path / "43" / "comm").write_text("python\n")
    assert thread_cpu_s(42, str(tmp_path)) == 37 / os.sysconf("SC_CLK_TCK")
    assert thread_cpu_s(44, str(tmp_path)) is None
    assert memory_management_threads(str(tmp_path)) == {"kdamond.0": 42}
    assert thread_cpu_s(os.getpid()) >= 0.0  # this process, from the real /proc


def test_the_sampler_records_aligned_series_and_stops():
    values = iter(range(10_000))
    lock = threading.Lock()

    def read():
        with lock:
            k = float(next(values))
        return {"cpu_steal": k, "kdamond.0": 2 * k}

    sampler = MachineSampler(period_s=0.005, read=read).start()
    wait_until(lambda: len(sampler.times_ns) >= 5)
    sampler.stop()
    n = len(sampler.times_ns)
    assert n >= 5 and sampler.times_ns == sorted(sampler.times_ns)
    assert len(sampler.values["cpu_steal"]) == len(sampler.values["kdamond.0"]) == n
    assert sampler.skipped_samples == 0
    assert sampler.values["kdamond.0"] == [2 * v for v in sampler.values["cpu_steal"]]
    time.sleep(0.03)
    assert len(sampler.times_ns) == n  # stopped


def test_the_probe_reports_gaps_above_its_threshold_and_parses_back(tmp_path):
    import io
    out = io.StringIO()
    # A threshold below the sleep itself: every wake-up is a "gap".
    wakeups = run_probe(0.05, threshold_ms=0.5, sleep_s=0.002, out=out)
    gaps, info = parse_probe_output(out.getvalue() + "Traceback: something\n")
    assert info["done"] and info["wakeups"] == wakeups >= 5
    assert len(gaps) == wakeups and all(g >= 0.5e6 for _, g, _ in gaps)
    assert [e for e, _, _ in gaps] == sorted(e for e, _, _ in gaps)
    assert info["notes"] == ["Traceback: something"]
    quiet = io.StringIO()
    run_probe(0.02, threshold_ms=1000.0, out=quiet)
    assert parse_probe_output(quiet.getvalue())[0] == []


def test_a_counter_that_goes_away_skips_samples_and_counts_them():
    calls = {"n": 0}

    def read():
        calls["n"] += 1
        values = {"cpu_steal": float(calls["n"])}
        if calls["n"] < 4:  # the first read (start) and two samples have the thread
            values["kswapd0"] = 0.0
        return values

    sampler = MachineSampler(period_s=0.005, read=read).start()
    wait_until(lambda: sampler.skipped_samples >= 3)
    sampler.stop()
    assert len(sampler.times_ns) == 2 and sampler.skipped_samples >= 3
    assert len(sampler.values["cpu_steal"]) == len(sampler.values["kswapd0"]) == 2
