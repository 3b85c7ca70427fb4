"""The sim node in its own process, driven over real DDS from this test process."""
import copy
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from ascento_core.joint_command import JointCommand, to_message_fields  # noqa: E402
from ascento_core.realtime import CPU_DMA_LATENCY  # noqa: E402
from ascento_core.robot import load_robot  # noqa: E402
from ascento_sim_bridge.client import ControllerClient  # noqa: E402
from ascento_sim_bridge.controllers import HoldController  # noqa: E402
from ascento_sim_bridge.launch import SimProcess, spin_until  # noqa: E402
from ascento_sim_bridge.node import (  # noqa: E402
    CLOCK_QOS,
    COMMAND_QOS,
    LATCHED_QOS,
    SENSOR_QOS,
    stamp_ns_of,
)

pytestmark = [pytest.mark.ros, pytest.mark.timeout(90)]

# The recorders share the executor with the controller, whose answer lets the sim publish the
# next period's 5 samples before they have taken the last one: a history of 5 would then drop
# it on the test's side. Depth is not part of QoS matching, so this still checks the sensor QoS.
RECORDER_QOS = copy.copy(SENSOR_QOS)
RECORDER_QOS.depth = 100


@pytest.fixture
def ros():
    rclpy.init()
    executor = EventsExecutor()
    yield executor
    rclpy.try_shutdown()


def diagnostics_values(msg: DiagnosticArray) -> dict:
    return {kv.key: kv.value for kv in msg.status[0].values}


def test_lockstep_across_two_processes_offers_the_robot_interface(ros):
    robot = load_robot()
    received = {"imu": [], "joint_states": [], "clock": [], "odom": [], "terrain": [],
                "contacts": [], "diagnostics": []}
    with SimProcess(["clock_mode=lockstep", "diagnostics_period_s=0.2",
                     "lockstep_wait_timeout_s=5.0"]) as sim:
        client = ControllerClient(robot, HoldController(robot), lockstep=True)
        append = lambda key: (lambda msg: received[key].append(msg))  # noqa: E731
        client.create_subscription(Imu, "imu", append("imu"), RECORDER_QOS)
        client.create_subscription(JointState, "joint_states", append("joint_states"),
                                   RECORDER_QOS)
        client.create_subscription(Clock, "/clock", append("clock"), CLOCK_QOS)
        client.create_subscription(Odometry, "sim_ground_truth/odom", append("odom"), SENSOR_QOS)
        client.create_subscription(Float64MultiArray, "sim_ground_truth/contacts",
                                   append("contacts"), SENSOR_QOS)
        client.create_subscription(String, "sim_ground_truth/terrain", append("terrain"),
                                   LATCHED_QOS)
        client.create_subscription(DiagnosticArray, "/diagnostics", append("diagnostics"), 10)
        ros.add_node(client)
        assert spin_until(ros, lambda: client.answered >= 60 and received["diagnostics"],
                          timeout_s=45, sim=sim), sim.log()
        sim.stop()
        client.destroy_node()

    states = received["joint_states"]
    assert list(states[-1].name) == list(robot.joint_names)
    assert all(len(m.position) == len(m.velocity) == len(m.effort) == 6 for m in states)
    stamps = np.array([stamp_ns_of(m.header.stamp) for m in states])
    steps = np.diff(stamps)
    assert np.all(steps == 4_000_000), f"joint_states at 250 Hz of sim time, none lost: {[(i, int(s)) for i, s in enumerate(steps) if s != 4_000_000]} of {len(steps)}"
    imu = received["imu"][-1]
    assert imu.header.frame_id == "imu_link"
    assert imu.orientation_covariance[0] > 0 and imu.linear_acceleration_covariance[8] > 0
    imu_stamps = [stamp_ns_of(m.header.stamp) for m in received["imu"]]
    assert imu_stamps == sorted(imu_stamps) and np.all(np.diff(imu_stamps) == 4_000_000)
    clock = [stamp_ns_of(m.clock) for m in received["clock"]]
    assert clock and all(t % 20_000_000 == 0 for t in clock)  # each control period start
    odom = received["odom"][-1]
    assert (odom.header.frame_id, odom.child_frame_id) == ("world", "base_link")
    assert len(received["contacts"][-1].data) == 6
    terrain = json.loads(received["terrain"][-1].data)
    assert terrain["kind"] == "flat" and terrain["seed"] == 0
    values = diagnostics_values(received["diagnostics"][-1])
    assert int(values["accepted"]) > 0 and values["lockstep_timeouts"] == "0"
    assert values["in_damping"] == "False"
    # The legs hold the home pose under PD: the commands arrived and were executed.
    position = np.asarray(states[-1].position)
    legs = robot.is_position_joint
    assert np.max(np.abs(position[legs] - robot.default_position_rad[legs])) < 0.1


def test_bad_commands_and_timeout_over_dds_lead_to_counted_damping(ros):
    robot = load_robot()
    node = rclpy.create_node("bad_command_test")
    publisher = node.create_publisher(JointState, "joint_commands", COMMAND_QOS)
    latest = {}
    node.create_subscription(DiagnosticArray, "/diagnostics",
                             lambda m: latest.update(diagnostics_values(m)), 10)
    ros.add_node(node)

    def send(**fields):
        msg = JointState()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.name = fields.get("name", list(robot.joint_names))
        msg.position = fields.get("position", [])
        msg.velocity = fields.get("velocity", [])
        msg.effort = fields.get("effort", [])
        publisher.publish(msg)

    def spin_for(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ros.spin_once(timeout_sec=0.02)

    # A 0.3 s timeout: a loaded machine may stall this process for a few periods mid-stream.
    with SimProcess(["clock_mode=realtime", "diagnostics_period_s=0.1",
                     "command_timeout_s=0.3", "cpu_latency_us=0"]) as sim:
        assert spin_until(ros, lambda: publisher.get_subscription_count() > 0 and latest,
                          timeout_s=30, sim=sim), sim.log()
        send(position=[float("nan")] * 6)
        send(position=[0.0] * 3)
        send(name=list(robot.joint_names[:5]) + ["warp_drive"])
        assert spin_until(ros, lambda: latest.get("rejected_total") == "3", timeout_s=10,
                          sim=sim), (latest, sim.log())
        assert latest["rejected_non_finite"] == "1" and latest["rejected_bad_length"] == "1"
        assert latest["rejected_unknown_joint"] == "1" and latest["accepted"] == "0"
        assert latest["in_damping"] == "True"

        hold = to_message_fields(JointCommand.hold(robot), robot)
        end = time.monotonic() + 0.6
        while time.monotonic() < end:  # a 50 Hz command stream
            send(**hold)
            spin_for(0.02)
        assert latest["in_damping"] == "False" and int(latest["accepted"]) > 10
        assert latest["timeouts"] == "0"
        assert spin_until(ros, lambda: latest.get("in_damping") == "True", timeout_s=5, sim=sim)
        assert latest["timeouts"] == "1"  # the stream stopped: timeout -> damping, latched
        assert sim.running(), "never a crash"
        sim.stop()
        summary = sim.summary()
    assert summary["rejected_total"] == 3 and summary["timeouts"] == 1
    assert "period_error_ms_p99" in summary
    # The PM QoS request of the sim process: held where the device is writable, else refused
    # with its reason (and a warning in the log); in the diagnostics as in the summary.
    held = os.access(CPU_DMA_LATENCY, os.W_OK)
    assert summary["cpu_latency_request"] == latest["cpu_latency_request"]
    assert (summary["cpu_latency_request"] == "held 0 us") if held else \
        summary["cpu_latency_request"].startswith("refused: ")
    node.destroy_node()


def test_reset_service_restarts_the_episode(ros):
    robot = load_robot()
    odom = []
    terrain = []
    with SimProcess(["clock_mode=lockstep", "spawn.x_m=0.5"]) as sim:
        wheels = JointCommand.hold(robot, velocity_rad_s=[0, 0, 0, 0, 10.0, 10.0])
        client = ControllerClient(robot, lambda reading: wheels, lockstep=True)
        client.create_subscription(Odometry, "sim_ground_truth/odom", odom.append, SENSOR_QOS)
        client.create_subscription(String, "sim_ground_truth/terrain",
                                   lambda m: terrain.append(json.loads(m.data)), LATCHED_QOS)
        reset = client.create_client(Trigger, "sim/reset")
        ros.add_node(client)
        assert spin_until(ros, lambda: client.answered >= 25 and odom, timeout_s=45, sim=sim)
        moved = odom[-1].pose.pose.position.x
        assert abs(moved - 0.5) > 0.05, "driven away from the spawn point"
        assert reset.wait_for_service(timeout_sec=10)
        future = reset.call_async(Trigger.Request())
        assert spin_until(ros, future.done, timeout_s=10, sim=sim)
        assert future.result().success
        assert spin_until(ros, lambda: len(terrain) >= 2, timeout_s=10, sim=sim), sim.log()
        assert terrain[-1]["episode"] == 2
        after = len(odom)
        assert spin_until(ros, lambda: len(odom) > after, timeout_s=10, sim=sim)
        first = next(m for m in odom[after - 1:] if abs(m.pose.pose.position.x - 0.5) < 0.02)
        assert abs(first.pose.pose.position.x - 0.5) < 0.02
        sim.stop()
        client.destroy_node()


def test_bad_configuration_fails_at_startup_naming_the_key():
    result = subprocess.run([sys.executable, "-m", "ascento_sim_bridge.node", "--set",
                             "imu.accel_noise_std_m_s2=-0.1"], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2
    assert "imu.accel_noise_std_m_s2" in result.stderr
    result = subprocess.run([sys.executable, "-m", "ascento_sim_bridge.node", "--set",
                             "sensor_rate_hz=300"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "sensor_rate_hz" in result.stderr


def test_a_cdr_template_that_differs_from_rclpy_refuses_to_start():
    from ascento_core.cdr import imu_template, joint_state_template
    from ascento_sim_bridge.node import check_templates_against_rclpy

    names = list(load_robot().joint_names)
    imu_msg, joint_msg = Imu(), JointState(name=names)
    imu_msg.header.frame_id = "imu_link"
    zeros = np.zeros(9)
    check_templates_against_rclpy(imu_template("imu_link", zeros, zeros, zeros), imu_msg,
                                  joint_state_template(names), joint_msg)
    with pytest.raises(RuntimeError, match="imu template differs"):
        check_templates_against_rclpy(imu_template("imu", zeros, zeros, zeros), imu_msg,
                                      joint_state_template(names), joint_msg)
    with pytest.raises(RuntimeError, match="joint_states template differs"):
        check_templates_against_rclpy(imu_template("imu_link", zeros, zeros, zeros), imu_msg,
                                      joint_state_template(names[::-1]), joint_msg)
