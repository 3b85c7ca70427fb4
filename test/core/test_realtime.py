"""The PM QoS CPU latency request (ascento_core.realtime): what it writes, how it fails, and on
a machine that allows it, that the kernel enforces it while it is held."""
import gc
import os
import struct

import pytest

from ascento_core.realtime import (CPU_DMA_LATENCY, CpuLatencyRequest, check_cpu_latency_us,
                                   cpu_latency_status, request_cpu_latency)


def test_writes_the_binary_int32_and_holds_it_until_closed(tmp_path):
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    with CpuLatencyRequest(25, device) as request:
        assert request.active and request.error is None
        assert device.read_bytes() == struct.pack("=i", 25)
        assert request.effective_us() == 25
        assert "held" in request.describe() and cpu_latency_status(request) == "held 25 us"
    assert not request.active and request.effective_us() is None


def test_a_refused_request_says_why_and_never_raises(tmp_path):
    missing = tmp_path / "no_such_device"
    request = CpuLatencyRequest(0, missing)
    assert not request.active
    assert str(missing) in request.error
    assert "NOT held" in request.describe()
    assert cpu_latency_status(request).startswith("refused: ")
    request.close()  # harmless


@pytest.mark.parametrize("bad", [-1, -5, 1.5, True, "0"])
@pytest.mark.filterwarnings("error::pytest.PytestUnraisableExceptionWarning")
def test_only_whole_non_negative_latencies_are_requests(bad):
    with pytest.raises(ValueError, match="latency_us"):
        CpuLatencyRequest(bad, "/nonexistent")
    gc.collect()  # the half-built object's __del__ must not raise


def test_minus_one_requests_nothing_and_the_config_check():
    assert request_cpu_latency(-1) is None
    assert cpu_latency_status(None) == "not requested"
    assert check_cpu_latency_us(-1) is None and check_cpu_latency_us(0) is None
    assert "-1" in check_cpu_latency_us(-2)


@pytest.mark.skipif(not os.access(CPU_DMA_LATENCY, os.W_OK),
                    reason=f"{CPU_DMA_LATENCY} is not writable here (needs root or a udev rule)")
def test_the_kernel_enforces_the_request_while_it_is_held():
    with request_cpu_latency(0) as request:
        assert request.active, request.error
        assert request.effective_us() == 0
