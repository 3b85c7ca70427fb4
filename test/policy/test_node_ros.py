"""The policy node over DDS in lockstep: stamps, services, safety reasons on policy/state,
shadow mode, refusals. A test driver plays the robot (tests need faults on demand)."""
import itertools

import numpy as np
import pytest
import rclpy
from std_msgs.msg import Bool

from ros_harness import LockstepHarness

pytestmark = pytest.mark.ros
_namespaces = itertools.count()


@pytest.fixture(scope="module")
def ros():
    rclpy.init()
    yield
    rclpy.shutdown()


@pytest.fixture
def harness(ros, onnx_actor, request):
    marker = request.node.get_closest_marker("policy_overrides")
    overrides = {"safety": {"stand_up_time_s": 0.2}}
    if marker:
        overrides.update(marker.args[0])
    h = LockstepHarness(onnx_actor, f"/policy_test_{next(_namespaces)}", overrides)
    yield h
    h.close()


def start_running(h, first_k=0):
    h.step(first_k)
    response = h.call("start")
    assert response.success, response.message
    k = first_k + 1
    while h.node.controller.safety.state.value != "RUNNING":
        h.step(k)
        k += 1
        assert k < first_k + 30
    return k


def test_damping_first_then_stand_up_and_run_with_stamped_commands(harness):
    h = harness
    assert h.fingerprints == [h.node.fingerprint] and len(h.node.fingerprint) == 12
    assert h.states[0] == "DAMPING: startup"
    first = h.step(0)
    assert list(first.position) == [] and list(first.name) == list(h.robot.joint_names)
    h.spin_until(lambda: h.observations and h.actions, what="observation and action")
    assert h.observations[-1].layout.dim[0].label == h.node.fingerprint
    assert len(h.observations[-1].data) == 27 and len(h.actions[-1].data) == 6
    k = start_running(h, 1)
    stand_up = h.commands[-2]
    assert len(stand_up.position) == 6
    h.wait_state("STAND_UP: policy/start")
    h.wait_state("RUNNING: stand-up complete")
    running = h.step(k)
    assert len(running.position) == 6 and len(running.velocity) == 6
    assert h.node.schedule.missed_ticks == 0
    ours = lambda: [st for m in h.diagnostics for st in m.status  # noqa: E731
                    if st.hardware_id == h.node.fingerprint]
    h.spin_until(lambda: ours(), what="/diagnostics of the policy node")
    values = {kv.key: kv.value for kv in ours()[0].values}
    for key in ("loop_rate_hz", "period_error_ms_p99", "compute_ms_p99", "state", "missed_ticks",
                "fault_stale_imu", "clamped_position", "fingerprint"):
        assert key in values, key


def test_estop_latch_and_reset_over_services(harness):
    h = harness
    k = start_running(h)
    h.estop_pub.publish(Bool(data=True))
    h.spin_until(lambda: h.states[-1] == "DAMPING: e-stop", what="e-stop state")
    assert list(h.step(k).position) == []
    refused = h.call("start")
    assert not refused.success and "e-stop latched" in refused.message
    assert not h.call("reset_estop").success  # still pressed
    h.estop_pub.publish(Bool(data=False))
    h.spin_for(0.2)
    assert h.call("reset_estop").success
    assert h.call("start").success
    h.spin_until(lambda: h.states[-1] == "STAND_UP: policy/start", what="STAND_UP again")


def test_stop_service(harness):
    h = harness
    k = start_running(h)
    assert h.call("stop").success
    h.wait_state("DAMPING: policy/stop")
    assert list(h.step(k).position) == []


def test_stale_imu_in_lockstep_answers_with_damping(harness):
    h = harness
    k = start_running(h)
    for i in range(3):  # the IMU stops; up to 3 periods old the node waits for it
        h.publish(k + i, imu=False)
        h.spin_for(0.05)
    assert h.node.controller.safety.state.value == "RUNNING"
    msg = h.step(k + 3, imu=False)  # the last IMU sample is 80 ms old now
    assert list(msg.position) == []
    h.wait_state("DAMPING: IMU is 80.0 ms old")


def test_nan_input_and_fall_reasons(harness):
    h = harness
    k = start_running(h)
    h.step(k, gyro=(0.0, float("nan"), 0.0))
    h.wait_state("DAMPING: imu.angular_velocity is not finite")
    h.step(k + 1)
    assert h.call("start").success
    k += 2
    while h.node.controller.safety.state.value != "RUNNING":
        h.step(k)
        k += 1
    tilt = 1.2
    h.step(k, orientation=(np.cos(tilt / 2), 0.0, np.sin(tilt / 2), 0.0))
    h.wait_state("DAMPING: tilt 1.200 rad beyond the limit 0.900 rad (fall)")


def test_joint_names_mismatch_refuses_to_run(harness):
    h = harness
    names = list(h.robot.joint_names)
    names[5] = "tail"
    h.publish(0, names=names)
    h.spin_for(0.3)
    response = h.call("start")
    assert not response.success
    assert "joint_states lacks joints ['right_wheel'] of the metadata" in response.message
    assert "joint_states reports joints ['tail']" in response.message


@pytest.mark.policy_overrides({"mode": "shadow"})
def test_shadow_mode_publishes_and_never_commands(harness):
    h = harness
    h.publish(0)
    h.spin_for(0.2)
    assert h.call("start").success
    h.wait_state("SHADOW: policy/start")
    for k in range(1, 6):
        shadow = h.step(k, topic="shadow")
        assert len(shadow.position) == 6
    h.spin_for(0.2)
    assert h.commands == []
    assert len(h.observations) >= 5 and len(h.actions) >= 5


def test_default_config_requests_no_cpu_latency(harness):
    assert harness.node.cpu_latency is None
    assert harness.node.summary()["cpu_latency_request"] == "not requested"


@pytest.mark.policy_overrides({"realtime_cpu_latency_us": 0})
def test_cpu_latency_request_is_held_while_the_node_lives(harness):
    import os

    from ascento_core.realtime import CPU_DMA_LATENCY

    request = harness.node.cpu_latency
    status = harness.node.summary()["cpu_latency_request"]
    if os.access(CPU_DMA_LATENCY, os.W_OK):
        assert request.active and status == "held 0 us"
        assert request.effective_us() == 0
    else:  # refused: said in the summary (and logged), the node runs on
        assert not request.active and status.startswith("refused: ")
    harness.step(0)  # the first tick publishes /diagnostics
    harness.spin_until(lambda: any(
        kv.key == "cpu_latency_request" and kv.value == status
        for msg in harness.diagnostics for s in msg.status for kv in s.values),
        what="diagnostics with the request")
    harness.node.destroy_node()
    assert not request.active  # released with the node, not at process exit
