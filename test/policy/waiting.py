"""Waiting in tests on what they assert, not on a fixed time."""
import time


def wait_until(condition, timeout_s: float = 30.0) -> None:
    """Returns once ``condition()`` is true or ``timeout_s`` has passed (the test's assertion
    then says which): a loaded CI host can starve a 5 ms loop or sampler thread for a fixed
    sleep's whole length (one tick in 0.5 s, seen on CI)."""
    give_up = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < give_up:
        time.sleep(0.005)
