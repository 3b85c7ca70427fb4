"""init_ros: SIGINT shuts ROS down without a KeyboardInterrupt raised inside a callback."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytest.importorskip("rclpy")

# A node whose timer callback is pure Python work almost all the time, so that a SIGINT lands
# inside it: with Python's default handler the interrupt is raised there (the executor logs
# "Exception in ... callback"); with init_ros the spin loop ends and the finally block runs.
CHILD = textwrap.dedent("""
    import time
    from ascento_core.ros_process import init_ros
    init_ros()
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    node = rclpy.create_node("sigint_probe")
    def busy():
        end = time.perf_counter() + 0.05
        while time.perf_counter() < end:
            pass
    node.create_timer(0.001, busy)
    executor = EventsExecutor()
    executor.add_node(node)
    print("spinning", flush=True)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException) as error:
        print("ended by", type(error).__name__, flush=True)
    finally:
        print("finally ran", flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
""")


def test_sigint_after_init_ros_ends_the_spin_loop_without_an_exception_in_a_callback():
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    assert child.stdout.readline().strip() == "spinning"
    time.sleep(0.5)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=20)
    assert child.returncode == 0, err
    assert "finally ran" in out, out + err
    assert "KeyboardInterrupt" not in out + err and "Exception in" not in err, out + err
