"""CallbackGuard: a stop signal inside a callback ends it quietly and is counted; real errors
stay loud. The subprocess test sends SIGINT into a busy callback of a real rclpy node, with and
without the guard (without it the executor logs the KeyboardInterrupt as FATAL)."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from ascento_core.callback_guard import CallbackGuard


class ContextStub:
    def __init__(self):
        self.up = True

    def ok(self):
        return self.up


def test_keyboard_interrupt_inside_a_callback_is_swallowed_counted_and_requests_a_stop():
    guard = CallbackGuard(lambda: True)

    def tick(msg):
        raise KeyboardInterrupt

    assert guard.wrap(tick)("msg") is None
    assert guard.stop_requested and guard.interrupted_callbacks == 1
    assert guard.errors_after_shutdown == 0


def test_an_error_while_the_context_is_up_is_raised_unchanged():
    guard = CallbackGuard(lambda: True)

    def tick(msg):
        raise ValueError("real bug")

    with pytest.raises(ValueError, match="real bug"):
        guard.wrap(tick)(1)
    assert not guard.stop_requested and guard.errors_after_shutdown == 0


def test_an_error_after_the_context_went_down_ends_the_callback_and_is_counted():
    context = ContextStub()
    guard = CallbackGuard(context.ok)

    def publish_after_shutdown(msg):
        context.up = False  # rclpy's SIGINT handler shut the context down mid-callback
        raise RuntimeError("publisher's context is invalid")

    assert guard.wrap(publish_after_shutdown)(1) is None
    assert guard.stop_requested and guard.errors_after_shutdown == 1
    assert "publisher's context is invalid" in guard.last_error_after_shutdown


def test_service_callbacks_answer_their_response_when_interrupted_and_pass_results_through():
    guard = CallbackGuard(lambda: True)
    response = object()

    def interrupted(request, response):
        raise KeyboardInterrupt

    assert guard.wrap_service(interrupted)(None, response) is response
    assert guard.wrap_service(lambda request, resp: "answer")(None, response) == "answer"
    assert guard.wrap(lambda msg: msg * 2)(21) == 42
    assert guard.wrap(test_an_error_while_the_context_is_up_is_raised_unchanged).__name__ == \
        "test_an_error_while_the_context_is_up_is_raised_unchanged"


def test_call_swallows_the_executors_runtime_error_only_after_shutdown():
    context = ContextStub()
    guard = CallbackGuard(context.ok)

    def spin_once(timeout_sec):
        raise RuntimeError("context invalid")

    with pytest.raises(RuntimeError):
        guard.call(spin_once, timeout_sec=0.1)
    context.up = False
    assert guard.call(spin_once, timeout_sec=0.1) is None
    assert guard.stop_requested and guard.errors_after_shutdown == 1


# A node whose timer callback is busy Python work almost all the time, so that a SIGINT lands
# inside it (in "plain" mode always: see busy_s). Modes: "guarded" = a node main as ours (init_ros + GuardedCallbacks), "plain" =
# rclpy.init and a plain Node, "hung" = init_ros, then stuck in a loop that checks no flag.
CHILD = textwrap.dedent("""
    import sys, time
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from ascento_core.callback_guard import GuardedCallbacks, init_ros, stop_signal_received

    mode = sys.argv[1]
    if mode == "plain":
        rclpy.init()
        node = Node("sigint_probe")
    else:
        init_ros()
        node = type("Probe", (GuardedCallbacks, Node), {})("sigint_probe")
    # "plain": one callback that stays busy until the SIGINT (10 s at most) and says when it
    # has started, so the signal cannot land between two callbacks (seen once in a full run:
    # KeyboardInterrupt raised in the spin loop, nothing logged).
    busy_s = 10.0 if mode == "plain" else 0.05
    announced = []
    def busy():
        if mode == "plain" and not announced:
            announced.append(True)
            print("in callback", flush=True)
        end = time.perf_counter() + busy_s
        while time.perf_counter() < end:
            pass
    node.create_timer(0.001, busy)
    executor = EventsExecutor()
    executor.add_node(node)
    print("spinning", flush=True)
    try:
        while mode == "hung":
            time.sleep(0.01)  # stuck where no flag is checked
        while rclpy.ok() and (mode == "plain" or not node.callback_guard.stop_requested):
            executor.spin_once(timeout_sec=0.1)
        print("loop ended, stop signal", stop_signal_received(), flush=True)
    except (KeyboardInterrupt, ExternalShutdownException) as error:
        print("ended by", type(error).__name__, flush=True)
    finally:
        if mode != "plain":
            print("context up in finally", node.context.ok(), flush=True)
            print("interrupted_callbacks", node.callback_guard.interrupted_callbacks, flush=True)
        print("finally ran", flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
""")


def sigint_child(mode: str, signals: int = 1):
    pytest.importorskip("rclpy")
    # SIGINT at its default in the child, as in a terminal: a test run started in the background
    # (`cmd &`, as CI harnesses do) inherits SIGINT ignored, and Python then installs no
    # KeyboardInterrupt handler, so rclpy's chained handler only shuts the context down.
    child = subprocess.Popen([sys.executable, "-c", CHILD, mode], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=os.environ.copy(),
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert child.stdout.readline().strip() == "spinning"
        if mode == "plain":
            assert child.stdout.readline().strip() == "in callback"
        for _ in range(signals):
            time.sleep(0.5)
            child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=20)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    return child.returncode, out, err


def test_sigint_after_init_ros_ends_the_loop_on_a_working_context_without_any_exception():
    code, out, err = sigint_child("guarded")
    assert code == 0, err
    assert "loop ended, stop signal True" in out, out + err
    assert "context up in finally True" in out and "interrupted_callbacks 0" in out, out + err
    assert "finally ran" in out, out + err
    assert "Exception in" not in err and "Traceback" not in err, out + err


def test_a_second_sigint_forces_a_loop_that_ignores_the_stop_flag():
    code, out, err = sigint_child("hung", signals=2)
    assert "ended by KeyboardInterrupt" in out and "finally ran" in out, out + err


def test_without_init_ros_the_executor_logs_the_interrupt_as_fatal():
    # The control case: what init_ros exists for (if rclpy ever stops doing this, it can go).
    code, out, err = sigint_child("plain")
    assert "Exception in 'timers' callback" in err, out + err


def test_the_guard_reports_the_process_stop_flag():
    from ascento_core import callback_guard

    guard = CallbackGuard(lambda: True)
    assert not guard.stop_requested
    callback_guard._stop_signal.set()
    try:
        assert guard.stop_requested and callback_guard.stop_signal_received()
    finally:
        callback_guard._stop_signal.clear()
    assert not guard.stop_requested


def test_a_loops_own_stop_requested_unwinds_quietly_without_being_counted():
    from ascento_core.callback_guard import StopRequested

    guard = CallbackGuard(lambda: True)

    def loop():
        raise StopRequested

    assert guard.call(loop) is None
    assert guard.stop_requested
    assert guard.interrupted_callbacks == 0 and guard.errors_after_shutdown == 0


def test_the_summary_reports_the_stop_and_its_counters():
    guard = CallbackGuard(lambda: True)
    guard.wrap(lambda msg: (_ for _ in ()).throw(KeyboardInterrupt))(None)
    assert guard.summary() == {"stop_requested": True, "stop_signal": None,
                               "interrupted_callbacks": 1, "errors_after_shutdown": 0}
