"""A machine stall probe: a thread that does nothing but sleep 1 ms at a real-time priority and
reports every wake-up that came much later (no ROS, no torch, no numpy here).

The policy benchmark runs it as a process of its own next to the policy node: a stall that the
policy loop and this probe see at the same moment is the machine's (the hypervisor paused the
VM, the host ran something else), not the node's. On the development VM it found a 30-85 ms
stall of every process every 120 s at a fixed wall-clock phase (docs/BENCHMARKS.md).

Output: one JSON line per gap, ``{"end_ns": CLOCK_MONOTONIC at wake-up, "gap_ns": ..., "utc":
...}``, then ``{"done": true, "wakeups": N}``. CLOCK_MONOTONIC is one clock for every process
of the machine, so gaps compare with the loop's wake-up times directly.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time


def run_probe(seconds: float, threshold_ms: float = 5.0, priority: int = 0, sleep_s: float = 0.001,
              out=sys.stdout) -> int:
    """Sleeps ``sleep_s`` in a loop for ``seconds``; writes each gap above ``threshold_ms``.
    Returns the number of wake-ups."""
    if priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except (PermissionError, OSError) as error:
            print(json.dumps({"note": f"SCHED_FIFO {priority} not set: {error}"}), file=out,
                  flush=True)
    threshold_ns = int(threshold_ms * 1e6)
    end_ns = time.monotonic_ns() + int(seconds * 1e9)
    last_ns = time.monotonic_ns()
    wakeups = 0
    while last_ns < end_ns:
        time.sleep(sleep_s)
        now_ns = time.monotonic_ns()
        wakeups += 1
        gap_ns = now_ns - last_ns
        if gap_ns > threshold_ns:
            utc = datetime.datetime.now(datetime.timezone.utc).strftime("%H:%M:%S.%f")[:-3]
            print(json.dumps({"end_ns": now_ns, "gap_ns": gap_ns, "utc": utc}), file=out,
                  flush=True)
        last_ns = now_ns
    print(json.dumps({"done": True, "wakeups": wakeups}), file=out, flush=True)
    return wakeups


def parse_probe_output(text: str) -> tuple[list[tuple[int, int, str]], dict]:
    """``([(end_ns, gap_ns, utc), ...], {"done": bool, "wakeups": int, "notes": [...]})``;
    a line that is not the probe's JSON (an error) is kept in the notes, which the benchmark
    prints."""
    gaps, info = [], {"done": False, "wakeups": 0, "notes": []}
    for line in text.splitlines():
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            info["notes"].append(line[:500])  # e.g. a traceback: shown, not dropped
            continue
        if "gap_ns" in record:
            gaps.append((int(record["end_ns"]), int(record["gap_ns"]), str(record["utc"])))
        elif record.get("done"):
            info.update(done=True, wakeups=int(record["wakeups"]))
        elif "note" in record:
            info["notes"].append(record["note"])
    return gaps, info


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, required=True)
    parser.add_argument("--threshold-ms", type=float, default=5.0)
    parser.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority (0: none)")
    args = parser.parse_args(argv)
    run_probe(args.seconds, args.threshold_ms, args.priority)
    return 0


if __name__ == "__main__":
    sys.exit(main())
