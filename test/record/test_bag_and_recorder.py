"""Recording: raw CDR over DDS into rosbag2 MCAP, metadata, read back message for message."""
import time

import pytest

from ascento_record.bag import BagError, BagWriter, bag_summary, read_bag, read_metadata
from ascento_record.recorder import RecordConfig, load_record_config, make_recorder
from ascento_core.config import ConfigError, load_config


def test_shipped_config_covers_the_interface_topics():
    config = load_record_config(None)
    for topic in ("imu", "joint_states", "joint_commands", "goal_pose", "stair_mode", "estop",
                  "policy/observation", "policy/action", "policy/state", "sim_ground_truth/odom"):
        assert topic in config.topics


@pytest.mark.parametrize("mapping, message", [
    ({"topics": {}}, "topics: at least one topic"),
    ({"topics": {"imu": "sensor_msgs/Imu"}}, "topics.imu: type 'sensor_msgs/Imu'"),
    ({"topics": {"imu": "sensor_msgs/msg/Imu"}, "latched_topics": ["estop"]},
     "latched_topics: 'estop' is not in topics"),
])
def test_bad_config_names_the_key(mapping, message):
    with pytest.raises(ConfigError, match=message):
        load_config(RecordConfig, mapping)


def test_writer_refuses_existing_folder_and_unknown_types(tmp_path):
    (tmp_path / "old").mkdir()
    with pytest.raises(BagError, match="exists"):
        BagWriter(tmp_path / "old", {"imu": "sensor_msgs/msg/Imu"}, {})
    with pytest.raises(BagError, match="not in the Jazzy type store"):
        BagWriter(tmp_path / "new", {"x": "my_msgs/msg/Thing"}, {})


@pytest.mark.ros
def test_recorder_writes_what_dds_delivered(tmp_path):
    rclpy = pytest.importorskip("rclpy")
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    context = rclpy.Context()
    rclpy.init(context=context)
    talker = rclpy.create_node("talker", context=context)
    recorder = rclpy.create_node("recorder", context=context)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    # published before the recorder exists: only TRANSIENT_LOCAL delivers it
    talker.create_publisher(String, "policy/contract_fingerprint", latched).publish(String(data="0123456789ab"))
    commands = talker.create_publisher(JointState, "joint_commands", 10)
    config = load_config(RecordConfig, {
        "topics": {"joint_commands": "sensor_msgs/msg/JointState",
                   "policy/contract_fingerprint": "std_msgs/msg/String"},
        "latched_topics": ["policy/contract_fingerprint"]})
    bag = tmp_path / "bag"
    writer = make_recorder(recorder, config, bag, {"purpose": "test"})
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(talker)
    executor.add_node(recorder)
    try:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and commands.get_subscription_count() == 0:
            executor.spin_once(timeout_sec=0.01)  # discovery
        for i in range(20):
            commands.publish(JointState(name=["left_hip"], position=[0.1 * i]))
        while time.monotonic() < deadline and (writer.counts["/joint_commands"] < 20 or
                                               "contract_fingerprint" not in writer.metadata):
            executor.spin_once(timeout_sec=0.01)
    finally:
        writer.close()
        executor.shutdown()
        talker.destroy_node()
        recorder.destroy_node()
        rclpy.shutdown(context=context)
    assert writer.counts["/joint_commands"] == 20
    metadata = read_metadata(bag)
    assert metadata["contract_fingerprint"] == "0123456789ab"
    assert metadata["purpose"] == "test" and metadata["git_commit"]
    positions = [deserialize_message(m.raw, JointState).position[0]
                 for m in read_bag(bag, ["/joint_commands"])]
    assert positions == pytest.approx([0.1 * i for i in range(20)])
    summary = bag_summary(bag)
    assert summary["topics"]["/joint_commands"] == {"type": "sensor_msgs/msg/JointState", "count": 20}
    assert (bag / "metadata.yaml").is_file() and list(bag.glob("*.mcap"))
