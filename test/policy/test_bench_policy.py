"""``ascento bench policy`` end to end, briefly: the figures the issue names are printed."""
import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros


@pytest.mark.timeout(150)
def test_bench_policy_prints_the_figures_of_a_short_run():
    result = subprocess.run([sys.executable, "-m", "ascento_core.cli", "bench", "policy",
                             "--json", "--seconds", "2", "--priority", "0"],
                            capture_output=True, text=True, timeout=140)
    assert result.returncode == 0, result.stderr[-3000:]
    figures = json.loads(result.stdout.strip().splitlines()[-1])
    for key in ("compute_ms_p50", "compute_ms_p99", "bare_inference_ms_p99",
                "period_error_ms_p99", "missed_ticks", "sensor_to_command_ms_p99"):
        assert key in figures, key
    assert figures["ticks"] >= 90  # 2 s at 50 Hz, a few may be missed on a busy machine
    assert 0.0 < figures["bare_inference_ms_p99"] <= figures["compute_ms_p99"]
    assert figures["state"] in ("RUNNING", "STAND_UP", "DAMPING")
    assert len(figures["compute_ms_p99_per_minute"]) == 1  # 2 s of ticks: one chunk
    assert figures["compute_ms_p99_per_minute"][0] > 0
    assert figures["cpu_steal_s"] is None or figures["cpu_steal_s"] >= 0
    assert figures["page_faults_major"] >= 0 and figures["page_faults_minor"] >= 0
    stalls = figures["stalls"]
    assert stalls["late_wakeup_threshold_ms"] == 2.0
    assert sum(stalls[f"missed_ticks_{c}"] for c in ("steal", "machine_stall",
                                                    "kernel_memory_work", "unexplained")) \
        <= figures["missed_ticks"]
    assert stalls["probe"]["gaps_over_5_ms"] >= 0 and stalls["probe"]["notes"] == []
    assert stalls["samples_skipped"] == 0 and stalls["late_wakeups_not_kept"] == 0
    assert "cpu_steal" in stalls["counters_sampled"] or not stalls["sampled"]
    assert isinstance(stalls["faults"], list)
    assert stalls["late_wakeups"] >= len(stalls["worst_late_wakeups"])
    assert figures["cpu_latency_request"] == "held 0 us" or \
        figures["cpu_latency_request"].startswith("refused: ")
