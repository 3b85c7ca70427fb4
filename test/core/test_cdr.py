"""Pre-serialized CDR templates equal rclpy's serialization byte for byte (alignment varies
with the frame id and joint-name lengths, so several are tried)."""
import numpy as np
import pytest

from ascento_core.cdr import (CdrLayoutError, imu_template, joint_state_template,
                              stamp_ns_of_raw)

serialization = pytest.importorskip("rclpy.serialization")
sensor_msgs = pytest.importorskip("sensor_msgs.msg")


def _stamp(msg, stamp_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)


@pytest.mark.parametrize("frame_id", ["", "i", "imu_link", "imu_link_0123"])
def test_imu_template_equals_rclpy(frame_id):
    rng = np.random.default_rng(len(frame_id))
    covariances = [rng.normal(size=9) for _ in range(3)]
    template = imu_template(frame_id, *covariances)
    msg = sensor_msgs.Imu()
    msg.header.frame_id = frame_id
    msg.orientation_covariance, msg.angular_velocity_covariance, \
        msg.linear_acceleration_covariance = (c.tolist() for c in covariances)
    for stamp_ns in (0, 1, 999_999_999, 12_345_678_901_234):
        q, w, a = rng.normal(size=4), rng.normal(size=3), rng.normal(size=3)
        msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q.tolist()
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = w.tolist()
        msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = \
            a.tolist()
        _stamp(msg, stamp_ns)
        template.set_stamp_ns(stamp_ns)
        template.set("orientation_xyzw", q)
        template.set("angular_velocity", w)
        template.set("linear_acceleration", a)
        raw = template.to_bytes()
        assert template.same_message_as(serialization.serialize_message(msg))
        assert serialization.deserialize_message(raw, sensor_msgs.Imu) == msg
        assert stamp_ns_of_raw(raw) == stamp_ns
        back = serialization.deserialize_message(raw, sensor_msgs.Imu)
        assert back.orientation.w == q[3] and back.linear_acceleration.z == a[2]


@pytest.mark.parametrize("names", [
    ["left_hip", "left_knee", "right_hip", "right_knee", "left_wheel", "right_wheel"],
    ["a"], ["ab", "abc", "abcd", "abcde", "abcdef", "abcdefg", "abcdefgh"]])
@pytest.mark.parametrize("effort", [True, False])
def test_joint_state_template_equals_rclpy(names, effort):
    rng = np.random.default_rng(len(names))
    template = joint_state_template(names, effort=effort, frame_id="base")
    msg = sensor_msgs.JointState()
    msg.header.frame_id = "base"
    msg.name = names
    for stamp_ns in (5, 7_000_000_123):
        values = {f: rng.normal(size=len(names)) for f in ("position", "velocity", "effort")}
        for field in ("position", "velocity") + (("effort",) if effort else ()):
            setattr(msg, field, values[field].tolist())
            template.set(field, values[field])
        _stamp(msg, stamp_ns)
        template.set_stamp_ns(stamp_ns)
        assert template.same_message_as(serialization.serialize_message(msg))
        assert serialization.deserialize_message(template.to_bytes(), sensor_msgs.JointState) == msg
        assert stamp_ns_of_raw(template.to_bytes()) == stamp_ns


def test_a_different_message_is_not_the_same():
    template = joint_state_template(["a", "b"])
    msg = sensor_msgs.JointState(name=["a", "b"], position=[0.0, 0.0], velocity=[0.0, 0.0],
                                 effort=[0.0, 1e-300])
    assert not template.same_message_as(serialization.serialize_message(msg))
    msg.effort = [0.0, 0.0]
    assert template.same_message_as(serialization.serialize_message(msg))
    msg.name = ["a", "c"]
    assert not template.same_message_as(serialization.serialize_message(msg))


def test_wrong_sizes_and_unknown_encodings_are_loud():
    template = joint_state_template(["a", "b"])
    with pytest.raises(CdrLayoutError, match="'position' holds 2 float64"):
        template.set("position", [1.0, 2.0, 3.0])
    with pytest.raises(CdrLayoutError, match="orientation_covariance needs 9"):
        imu_template("imu", np.zeros(8), np.zeros(9), np.zeros(9))
    assert stamp_ns_of_raw(b"\x00\x00\x00\x00" + bytes(8)) is None  # big endian: deserialize
    assert stamp_ns_of_raw(b"\x00\x01") is None


def test_qos_profiles_are_the_documented_ones():
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    from ascento_core.qos import QOS_SPECS, rclpy_profile

    sensor = rclpy_profile("sensor")
    assert sensor.reliability == ReliabilityPolicy.BEST_EFFORT and sensor.depth == 10
    assert rclpy_profile("sensor", depth=50).depth == 50
    assert rclpy_profile("latched").durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert rclpy_profile("command").reliability == ReliabilityPolicy.RELIABLE
    assert set(QOS_SPECS) == {"sensor", "command", "latched", "clock"}
    with pytest.raises(KeyError, match="unknown QoS profile 'sensors'"):
        rclpy_profile("sensors")


def test_between_periods_reads_the_stamp_from_the_bytes():
    from ascento_core.cdr import between_periods

    template = joint_state_template(["a"])
    for stamp_ns, between in ((0, False), (20_000_000, False), (4_000_000, True),
                              (1_000_020_000_000, False), (1_000_020_000_001, True)):
        template.set_stamp_ns(stamp_ns)
        assert between_periods(template.to_bytes(), 20_000_000) is between
    assert between_periods(b"\x00\x00\x00\x00" + bytes(8), 20_000_000) is False
