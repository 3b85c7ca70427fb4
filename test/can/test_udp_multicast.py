"""Cross-process: emulated motors in one process, the driver (and its ROS node) in others,
over python-can's udp_multicast. Skips cleanly where multicast cannot start (no route)."""
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import numpy as np
import pytest
import yaml

from ascento_core.config import load_config
from ascento_core.joint_command import JointCommand
from ascento_core.paths import config_file
from ascento_core.robot import load_robot
from ascento_can.driver import CanMotorDriver, open_buses
from ascento_can.motor_config import CanConfig

pytestmark = pytest.mark.slow


def _multicast_config(tmp_path: Path) -> Path:
    groups = [f"239.{random.randint(1, 254)}.{random.randint(1, 254)}.{i}" for i in (1, 2)]
    shipped = yaml.safe_load(config_file("ascento_can", "can.yaml").read_text())["can"]
    rename = dict(zip(shipped["buses"], groups))
    # A loaded 2-core CI machine delays replies across processes: be tolerant here; the fault
    # logic itself is tested on the virtual bus (test_driver.py).
    shipped.update(interface="udp_multicast", buses=groups, reply_timeout_s=0.02,
                   max_missed_replies=100, cycle_rate_hz=100.0)
    for motor in shipped["motors"].values():
        motor["bus"] = rename[motor["bus"]]
    path = tmp_path / "can.yaml"
    path.write_text(yaml.safe_dump({"can": shipped}))
    return path


@pytest.fixture
def multicast(tmp_path):
    try:
        probe = can.Bus(interface="udp_multicast", channel="239.74.163.2", ignore_config=True)
        probe.shutdown()
    except Exception as error:  # noqa: BLE001 - any start failure means: not on this host
        pytest.skip(f"udp_multicast cannot start here: {error}")
    path = _multicast_config(tmp_path)
    emulator = subprocess.Popen([sys.executable, "-m", "ascento_core.cli", "can", "emulate",
                                 "--config", str(path)], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
    line = emulator.stdout.readline()
    if "emulating 6 motors" not in line:
        emulator.kill()
        pytest.fail(f"emulator did not start: {line}{emulator.stdout.read()}")
    yield path
    emulator.terminate()
    emulator.wait(timeout=10)


def test_driver_talks_to_motors_in_another_process(multicast):
    config = load_config(CanConfig, yaml.safe_load(multicast.read_text())["can"])
    robot = load_robot()
    buses = open_buses(config)
    try:
        driver = CanMotorDriver(config, robot, buses)
        driver.start()
        assert driver.fault is None, driver.fault
        period = 1.0 / config.cycle_rate_hz
        legs = robot.is_position_joint
        deadline = time.monotonic() + 10.0  # the rotors settle in ~0.2 s; a loaded CI is slower
        cycles = 0
        while time.monotonic() < deadline:
            started = time.monotonic()
            driver.accept(JointCommand.hold(robot), now_s=started)  # a controller keeps commanding
            driver.cycle()
            cycles += 1
            error = driver.state.position_rad[legs] - robot.default_position_rad[legs]
            if cycles > 50 and np.abs(error).max() < 0.02:
                break
            time.sleep(max(0.0, period - (time.monotonic() - started)))
        assert driver.fault is None, driver.fault
        # the emulated rotors are pulled to the default pose by the motors' own PD
        np.testing.assert_allclose(driver.state.position_rad[legs], robot.default_position_rad[legs],
                                   atol=0.02)
        # our own command frames come back through multicast loopback and are filtered
        assert driver.counters.foreign_frames > 0
        assert all(m.replies >= 50 for m in driver.motors)
    finally:
        for bus in buses.values():
            bus.shutdown()


@pytest.mark.ros
def test_driver_node_over_dds_and_can(multicast):
    rclpy = pytest.importorskip("rclpy")
    from rclpy.executors import SingleThreadedExecutor
    from ascento_core.qos import rclpy_profile
    from sensor_msgs.msg import JointState

    node_proc = subprocess.Popen([sys.executable, "-m", "ascento_core.cli", "can", "drive",
                                  "--config", str(multicast)], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("can_probe", context=context)
    states, faults = [], []
    node.create_subscription(JointState, "joint_states", states.append,
                             rclpy_profile("sensor"))
    from diagnostic_msgs.msg import DiagnosticArray

    node.create_subscription(DiagnosticArray, "/diagnostics",
                             lambda m: faults.extend(kv.value for s in m.status for kv in s.values
                                                     if kv.key == "fault" and kv.value), 10)
    pub = node.create_publisher(JointState, "joint_commands", rclpy_profile("command"))
    robot = load_robot()
    target = robot.default_position_rad.copy()
    target[robot.index("left_knee")] = 1.5
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
            msg = JointState(name=list(robot.joint_names), position=target.tolist(),
                             velocity=[0.0] * 6)
            pub.publish(msg)
            if states and abs(states[-1].position[robot.index("left_knee")] - 1.5) < 0.05:
                break
        assert node_proc.poll() is None, node_proc.stdout.read()
        assert states, "no joint_states from the CAN driver node"
        assert list(states[-1].name) == list(robot.joint_names)
        assert states[-1].position[robot.index("left_knee")] == pytest.approx(1.5, abs=0.05), faults
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        node_proc.send_signal(signal.SIGINT)  # Ctrl-C: stop cycles, exit motor mode, no traceback
        output, _ = node_proc.communicate(timeout=20)
    assert "motors stopped" in output, output[-3000:]
    assert "Traceback" not in output, output[-3000:]
    assert node_proc.returncode == 0, output[-3000:]
