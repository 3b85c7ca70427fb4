"""The teleop node end to end: js bytes into a FIFO -> goal_pose / stair_mode / estop over DDS."""
import math
import os
import time

import pytest

rclpy = pytest.importorskip("rclpy")
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402

from ascento_core.config import load_config  # noqa: E402
from ascento_teleop.joystick import JS_EVENT_AXIS, JS_EVENT_BUTTON, js_event_bytes  # noqa: E402
from ascento_teleop.mapping import TeleopConfig  # noqa: E402
from ascento_teleop.node import LATCHED_QOS, COMMAND_QOS, TeleopNode  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture
def ros():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def _spin_until(executor, predicate, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
        if predicate():
            return True
    return False


def test_fifo_joystick_drives_topics_and_loss_stops_heartbeat(tmp_path, ros):
    fifo = tmp_path / "js0"
    os.mkfifo(fifo)
    writer = os.open(fifo, os.O_RDWR | os.O_NONBLOCK)  # keeps the FIFO open like a device
    config = load_config(TeleopConfig, {"device_path": str(fifo), "publish_rate_hz": 50.0,
                                        "reconnect_period_s": 0.2})
    teleop = TeleopNode(config, context=ros)
    listener = rclpy.create_node("listener", context=ros)
    goals, stairs, estops = [], [], []
    listener.create_subscription(PoseStamped, "goal_pose", goals.append, COMMAND_QOS)
    listener.create_subscription(Bool, "stair_mode", lambda m: stairs.append(m.data), LATCHED_QOS)
    listener.create_subscription(Bool, "estop", lambda m: estops.append(m.data), LATCHED_QOS)
    executor = SingleThreadedExecutor(context=ros)
    executor.add_node(teleop)
    executor.add_node(listener)
    try:
        assert _spin_until(executor, lambda: goals and stairs == [False] and estops == [False])
        assert goals[-1].pose.position.x == 0.0  # at rest: hold position

        # deadman + full forward + yaw left half + stair toggle
        os.write(writer, js_event_bytes(JS_EVENT_BUTTON, config.deadman_button, 1)
                 + js_event_bytes(JS_EVENT_AXIS, config.forward_axis.index, -32767)
                 + js_event_bytes(JS_EVENT_AXIS, config.yaw_axis.index, -32767)
                 + js_event_bytes(JS_EVENT_BUTTON, config.stair_mode_button, 1))
        assert _spin_until(executor, lambda: goals[-1].pose.position.x > 0.99 and stairs[-1])
        yaw = 2.0 * math.atan2(goals[-1].pose.orientation.z, goals[-1].pose.orientation.w)
        assert yaw == pytest.approx(config.max_heading_error_rad, abs=1e-6)
        assert goals[-1].header.frame_id == "base_yaw"

        os.write(writer, js_event_bytes(JS_EVENT_BUTTON, config.estop_button, 1))
        assert _spin_until(executor, lambda: estops[-1] is True)

        os.close(writer)  # the device disappears
        assert _spin_until(executor, lambda: teleop.disconnects == 1)
        count = len(goals)
        _spin_until(executor, lambda: False, timeout_s=0.5)
        assert len(goals) == count, "goal_pose heartbeat must stop when the joystick is lost"
    finally:
        executor.shutdown()
        teleop._close()
        teleop.destroy_node()
        listener.destroy_node()

