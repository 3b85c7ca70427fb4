"""Absolute-deadline scheduling and loop statistics (pure: times are passed in, in ns).

Deadlines are ``first + k * period`` (integers, no accumulated float error): the loop never drifts
and a late tick does not push later ones ("sleep after compute" would make the period 20 ms +
compute). A tick that wakes after the *following* deadline has passed skips the deadlines in
between; each one is counted in ``missed_ticks``. A tick whose compute ends after the next
deadline is an ``overrun``.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import gc
import os
import threading
import time
from collections import deque

import numpy as np


class RollingStats:
    """The last ``capacity`` samples (a ring buffer) for percentiles, plus running count/max."""

    def __init__(self, capacity: int = 65536):
        self._values = np.zeros(capacity, dtype=np.float64)
        self._next = 0
        self.count = 0
        self.max = float("nan")

    def add(self, value: float) -> None:
        self._values[self._next] = value
        self._next = (self._next + 1) % self._values.size
        self.count += 1
        self.max = value if not self.max >= value else self.max

    def values(self, window: int | None = None) -> np.ndarray:
        """The stored samples (any order), or only the latest ``window`` of them."""
        stored = min(self.count, self._values.size)
        if window is None or window >= stored:
            return self._values[:stored]
        start = self._next - window
        if start >= 0:
            return self._values[start:self._next]
        return np.concatenate([self._values[start:], self._values[:self._next]])

    def chronological(self) -> np.ndarray:
        """The stored samples, oldest first."""
        if self.count <= self._values.size:
            return self._values[:self.count].copy()
        return np.concatenate([self._values[self._next:], self._values[:self._next]])

    def chunk_percentiles(self, q: float, chunk: int) -> list[float]:
        """``q``-th percentile of each run of ``chunk`` consecutive samples (the last one may be
        shorter): whether a tail is spread over a run or sits in a few bad stretches."""
        values = self.chronological()
        return [float(np.percentile(values[i:i + chunk], q))
                for i in range(0, values.size, chunk)]

    def percentile(self, q: float, window: int | None = None) -> float:
        """Over every stored sample, or the latest ``window`` (a full window of 65536 costs
        ~1 ms: too much for the 1 Hz diagnostics inside the loop's slack)."""
        values = self.values(window)
        return float(np.percentile(values, q)) if values.size else float("nan")

    def mean(self) -> float:
        values = self.values()
        return float(values.mean()) if values.size else float("nan")

    def summary(self, scale: float = 1.0) -> dict:
        return {"p50": self.percentile(50) * scale, "p99": self.percentile(99) * scale,
                "max": self.max * scale, "mean": self.mean() * scale, "count": self.count}


class DeadlineSchedule:
    """``late_wakeups`` keeps the latest ``LATE_WAKEUPS_KEPT`` wake-ups at least
    ``late_threshold_ns`` after their deadline as ``(woke_ns, late_ns, missed)``: where a
    benchmark or a log can look for what stalled the loop (CPU steal, page faults, ...)."""

    LATE_WAKEUPS_KEPT = 1024

    def __init__(self, period_ns: int, first_deadline_ns: int, late_threshold_ns: int | None = None):
        if period_ns <= 0:
            raise ValueError(f"period_ns must be > 0, got {period_ns}")
        self.period_ns = int(period_ns)
        self.next_deadline_ns = int(first_deadline_ns)
        self.ticks = 0
        self.missed_ticks = 0
        self.overruns = 0
        # A tenth of the period by default: 2 ms at 50 Hz, ten times the period error target.
        self.late_threshold_ns = (self.period_ns // 10 if late_threshold_ns is None
                                  else int(late_threshold_ns))
        self.late_wakeups: deque[tuple[int, int, int]] = deque(maxlen=self.LATE_WAKEUPS_KEPT)
        self.late_wakeups_total = 0  # kept or not

    @staticmethod
    def aligned(now_ns: int, period_ns: int) -> int:
        """The first period boundary (a multiple of the period on that clock) at or after now."""
        return -(-int(now_ns) // period_ns) * period_ns

    def wake(self, now_ns: int) -> tuple[int, int]:
        """Called on waking for ``next_deadline_ns``: (deadline this tick serves, missed count).

        If ``now`` is already past later deadlines, the tick serves the latest one and the
        ones before it are counted as missed.
        """
        late = int(now_ns) - self.next_deadline_ns
        missed = late // self.period_ns if late >= self.period_ns else 0
        self.missed_ticks += missed
        if late >= self.late_threshold_ns:
            self.late_wakeups.append((int(now_ns), late, missed))
            self.late_wakeups_total += 1
        deadline = self.next_deadline_ns + missed * self.period_ns
        self.next_deadline_ns = deadline + self.period_ns
        self.ticks += 1
        return deadline, missed

    def done(self, now_ns: int) -> bool:
        """Called when the tick's work is done; True (and counted) if it overran."""
        if int(now_ns) > self.next_deadline_ns:
            self.overruns += 1
            return True
        return False

    def serve_stamp(self, stamp_ns: int) -> int | None:
        """Lockstep: a sensor sample stamped ``stamp_ns`` arrived; the missed count if it is the
        sample of the next period start (or a later one), else None (not a tick).

        Period starts are the multiples of the period on the sim clock.
        """
        stamp_ns = int(stamp_ns)
        if stamp_ns < self.next_deadline_ns or stamp_ns % self.period_ns != 0:
            return None
        missed = (stamp_ns - self.next_deadline_ns) // self.period_ns
        self.missed_ticks += missed
        self.next_deadline_ns = stamp_ns + self.period_ns
        self.ticks += 1
        return missed


class LoopStats:
    """Everything /diagnostics and the benchmark report about the loop."""

    def __init__(self, capacity: int = 65536):
        self.capacity = capacity
        self.reset()

    def reset(self) -> None:
        """Forget every sample (the benchmark drops its warm-up this way)."""
        capacity = self.capacity
        self.period_error_s = RollingStats(capacity)
        self.compute_s = RollingStats(capacity)  # observation + inference + publish
        self.inference_s = RollingStats(capacity)  # the network call alone
        self.observation_s = RollingStats(capacity)  # building the observation vector
        self.publish_s = RollingStats(capacity)  # observation, action and command messages
        self.sensor_to_command_s = RollingStats(capacity)  # command publish - sensor stamp
        self.tick_interval_s = RollingStats(capacity)
        self.gc_s = RollingStats(capacity)  # garbage collection in the slack after a tick
        self._last_tick_s: float | None = None

    def tick_started(self, now_s: float) -> None:
        if self._last_tick_s is not None:
            self.tick_interval_s.add(now_s - self._last_tick_s)
        self._last_tick_s = now_s

    def loop_rate_hz(self) -> float:
        mean = self.tick_interval_s.mean()
        return 1.0 / mean if mean > 0 else float("nan")


def sleep_until_monotonic_ns(deadline_ns: int) -> None:
    """Sleep until ``deadline_ns`` on CLOCK_MONOTONIC (absolute: no drift from the wake-up)."""
    remaining = deadline_ns - time.monotonic_ns()
    if remaining > 0:
        # CPython >= 3.11 sleeps with clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) internally.
        time.sleep(remaining / 1e9)


def tune_realtime_thread(priority: int = 0) -> list[str]:
    """Best effort for the calling thread: 1 us timer slack (default 50 us) and SCHED_FIFO.

    Returns what could not be done (logged by the caller, never silently ignored).
    """
    notes = []
    libc_name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(libc_name, use_errno=True)
        PR_SET_TIMERSLACK = 29
        if libc.prctl(PR_SET_TIMERSLACK, ctypes.c_ulong(1000), 0, 0, 0) != 0:
            notes.append(f"timer slack not set: errno {ctypes.get_errno()}")
    except (OSError, AttributeError) as error:
        notes.append(f"timer slack not set: {error}")
    if priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except (PermissionError, OSError) as error:
            notes.append(f"SCHED_FIFO {priority} not set: {error}")
    return notes


class RealtimeLoop:
    """Calls ``tick(deadline_ns, woke_ns)`` at absolute deadlines on CLOCK_MONOTONIC.

    ``run(should_stop, idle)`` runs in the calling thread and hands the time between ticks to
    ``idle(timeout_s)`` (the ROS executor's spin_once) until ``guard_s`` before the deadline, then
    sleeps to the deadline: one thread, so callbacks never hold the GIL when a tick is due.
    ``start()`` runs the same loop in a thread of its own (no idle work).
    """

    def __init__(self, period_s: float, tick, stats: LoopStats, priority: int = 0, log=print,
                 guard_s: float = 0.001, prepare=None, prepare_lead_s: float = 0.0):
        self.period_ns = int(round(period_s * 1e9))
        self.schedule = DeadlineSchedule(
            self.period_ns, DeadlineSchedule.aligned(time.monotonic_ns() + self.period_ns,
                                                     self.period_ns))
        self._tick = tick
        self._stats = stats
        self._priority = priority
        self._log = log
        self._guard_ns = int(guard_s * 1e9)
        # ``prepare()`` runs ``prepare_lead_s`` before each deadline (cache warm-up of the tick).
        self._prepare = prepare if prepare_lead_s > 0 else None
        self._prepare_lead_ns = int(prepare_lead_s * 1e9)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._thread = threading.Thread(target=self.run, name="policy-loop", daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 1.0) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout_s)

    def run(self, should_stop=None, idle=None) -> None:
        for note in tune_realtime_thread(self._priority):
            self._log(f"realtime loop: {note}")
        schedule = self.schedule
        collector = SlackCollector(self._stats)
        if schedule.ticks == 0:
            # The first deadline counts from now: the set-up above (a full collection) must not
            # show up as missed ticks.
            schedule.next_deadline_ns = DeadlineSchedule.aligned(
                time.monotonic_ns() + self.period_ns, self.period_ns)
        try:
            self._run(schedule, collector, should_stop, idle)
        finally:
            collector.restore()

    def _run(self, schedule, collector, should_stop, idle) -> None:
        while not self._stop.is_set() and not (should_stop is not None and should_stop()):
            if idle is not None:
                while True:
                    remaining_ns = schedule.next_deadline_ns - self._guard_ns - time.monotonic_ns()
                    if remaining_ns <= 0:
                        break
                    idle(remaining_ns / 1e9)
            if self._prepare is not None:
                sleep_until_monotonic_ns(schedule.next_deadline_ns - self._prepare_lead_ns)
                self._prepare()
                # Busy-wait the rest of the lead: a sleep would hand the core (and its caches)
                # to another process right after the warm-up.
                deadline_ns = schedule.next_deadline_ns
                while time.monotonic_ns() < deadline_ns:
                    pass
            sleep_until_monotonic_ns(schedule.next_deadline_ns)
            woke_ns = time.monotonic_ns()
            deadline_ns, missed = schedule.wake(woke_ns)
            self._stats.period_error_s.add((woke_ns - deadline_ns) / 1e9)
            self._tick(deadline_ns, woke_ns)
            schedule.done(time.monotonic_ns())
            collector.after_tick()


class SlackCollector:
    """Python's garbage collector, run in the slack right after a tick instead of whenever an
    allocation count trips it (a full collection of a process holding torch takes milliseconds
    and was the cause of late wake-ups). Objects alive at the start are frozen (never scanned).
    Generation 0 after every tick, 1 every second, 2 every minute; times in ``stats.gc_s``.
    """

    def __init__(self, stats: LoopStats, ticks_per_gen1: int = 50, ticks_per_gen2: int = 3000):
        self._stats = stats
        self._was_enabled = gc.isenabled()
        self._ticks = 0
        self._gen1, self._gen2 = ticks_per_gen1, ticks_per_gen2
        gc.collect()
        gc.freeze()
        gc.disable()

    def after_tick(self) -> None:
        self._ticks += 1
        generation = 2 if self._ticks % self._gen2 == 0 else 1 if self._ticks % self._gen1 == 0 else 0
        start = time.perf_counter()
        gc.collect(generation)
        self._stats.gc_s.add(time.perf_counter() - start)

    def restore(self) -> None:
        gc.unfreeze()
        if self._was_enabled:
            gc.enable()
