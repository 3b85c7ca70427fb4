"""Process-level real-time settings shared by the nodes (no ROS here).

A CPU that has nothing to run halts in an idle state; the wake-up for the next timer or DDS
message then waits for that state's exit. On a virtual machine a halted vCPU is descheduled by
the host, and the exit costs tens of microseconds to milliseconds. Measured on the 2-vCPU
development VM (docs/BENCHMARKS.md): with a 0 us request held, the policy node's compute p99
went from 0.49-0.51 to 0.30-0.38 ms, its period error p99 from 0.13 to 0.05-0.06 ms with no
missed tick, and the lockstep sim from 22-23 to 35-36 simulated seconds per wall second.

The request is Linux's PM QoS CPU latency interface, ``/dev/cpu_dma_latency`` (what cyclictest
holds while it measures): the kernel keeps every CPU out of idle states whose exit latency
exceeds the request for as long as the file stays open, and drops it when the file is closed
or the process ends. 0 us makes idle CPUs poll: a core stays busy (power, heat) while the node
runs, which is why it is a setting and not always on.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

CPU_DMA_LATENCY = Path("/dev/cpu_dma_latency")
NOT_REQUESTED = -1  # the configuration value that leaves the system's idle states alone


class CpuLatencyRequest:
    """Holds a PM QoS CPU latency request while open (context manager, or :meth:`close`).

    Opening never raises for a system that refuses it (no device, no permission): ``error``
    says why and ``active`` is False, so that a node can log it and go on, as it does for a
    SCHED_FIFO priority it may not set.
    """

    def __init__(self, latency_us: int, device: Path | str = CPU_DMA_LATENCY):
        self._fd: int | None = None  # first: __del__ runs on an object whose __init__ raised
        if isinstance(latency_us, bool) or not isinstance(latency_us, int) or latency_us < 0:
            raise ValueError(f"latency_us must be an integer >= 0, got {latency_us!r}")
        self.requested_us = latency_us
        self.device = Path(device)
        self.error: str | None = None
        try:
            fd = os.open(self.device, os.O_RDWR)
        except OSError as error:
            self.error = f"{self.device}: {error.strerror or error}"
            return
        try:
            # The binary form (a native int32) is what the device takes; the kernel keeps the
            # request as long as this descriptor stays open.
            os.write(fd, struct.pack("=i", latency_us))
        except OSError as error:
            os.close(fd)
            self.error = f"{self.device}: write refused: {error.strerror or error}"
            return
        self._fd = fd

    @property
    def active(self) -> bool:
        return self._fd is not None

    def effective_us(self) -> int | None:
        """The latency the kernel now enforces (the smallest of all open requests), or None."""
        if self._fd is None:
            return None
        try:
            raw = os.pread(self._fd, 4, 0)
        except OSError:
            return None
        return struct.unpack("=i", raw)[0] if len(raw) == 4 else None

    def describe(self) -> str:
        if self.active:
            effective = self.effective_us()
            return (f"CPU latency request {self.requested_us} us held on {self.device}"
                    + (f" (enforced: {effective} us)" if effective is not None else ""))
        return f"CPU latency request {self.requested_us} us NOT held: {self.error}"

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "CpuLatencyRequest":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # the kernel drops it at exit anyway; this covers a dropped object
        self.close()


def request_cpu_latency(latency_us: int, device: Path | str = CPU_DMA_LATENCY
                        ) -> CpuLatencyRequest | None:
    """``None`` for :data:`NOT_REQUESTED` (-1), else the (possibly failed) request."""
    if latency_us == NOT_REQUESTED:
        return None
    return CpuLatencyRequest(latency_us, device)


def cpu_latency_status(request: CpuLatencyRequest | None) -> str:
    """Short form for diagnostics and summaries: 'not requested', 'held 0 us', 'refused: ...'."""
    if request is None:
        return "not requested"
    return f"held {request.requested_us} us" if request.active else f"refused: {request.error}"


def log_cpu_latency(logger, request: CpuLatencyRequest | None, key: str) -> None:
    """One line for a node's log: held (info) or refused (warning, naming the config key)."""
    if request is None:
        return
    if request.active:
        logger.info(f"{key}: {request.describe()}")
    else:
        logger.warning(f"{key}: {request.describe()}; wake-ups keep the idle-state exit latency")


def check_cpu_latency_us(value: int) -> str | None:
    """The config check (ascento_core.config style): -1 or a latency >= 0 us."""
    if value < NOT_REQUESTED:
        return "must be -1 (leave the system's idle states) or a latency >= 0 us"
    return None


CPU_LATENCY_HELP = (
    "PM QoS CPU latency request held while the node runs, us (/dev/cpu_dma_latency, as "
    "cyclictest does): 0 keeps idle CPUs polling so that wake-ups are not delayed by an "
    "idle-state exit (measured: docs/BENCHMARKS.md), at the cost of a busy core; -1 = leave the "
    "system's idle states. Needs write access to /dev/cpu_dma_latency (root or a udev rule); "
    "refused, the node logs a warning and runs on")
