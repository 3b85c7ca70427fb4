"""Hardware-in-the-loop replay: a recorded lockstep run, replayed open loop, is reproduced.

The recording is a real run over DDS: lockstep sim node in a subprocess, the balance controller
and the recorder in this process. Replaying its joint_commands into a fresh lockstep sim on the
recorded terrain must give the recorded joint trajectory (lockstep is deterministic), and a
changed twin (friction) must show up as a non-zero error.
"""
import time

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from ascento_core.robot import load_robot  # noqa: E402
from ascento_record.bag import read_metadata  # noqa: E402
from ascento_record.recorder import load_record_config, make_recorder  # noqa: E402
from ascento_record.replay import replay_commands  # noqa: E402
from ascento_sim_bridge.client import ControllerClient  # noqa: E402
from ascento_sim_bridge.controllers import BalanceController  # noqa: E402
from ascento_sim_bridge.launch import SimProcess  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]
PERIODS = 60


@pytest.fixture(scope="module")
def recorded_bag(tmp_path_factory):
    bag = tmp_path_factory.mktemp("rec") / "bag"
    robot = load_robot()
    answered = []
    with SimProcess(["clock_mode=lockstep", "terrain.kind=step", "terrain.params.height_m=0.14",
                     "seed=7"], duration_s=3.0):
        rclpy.init()
        try:
            client = ControllerClient(robot, BalanceController(robot),
                                      on_answer=lambda reading, command: answered.append(reading.stamp_ns))
            recorder_node = rclpy.create_node("recorder")
            writer = make_recorder(recorder_node, load_record_config(None), bag)
            executor = SingleThreadedExecutor()
            executor.add_node(client)
            executor.add_node(recorder_node)
            deadline = time.monotonic() + 60
            while len(answered) < PERIODS and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            # the periods answered so far are recorded; stop answering, let the last ones land
            executor.remove_node(client)
            end = time.monotonic() + 1.0
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            writer.close()
            executor.shutdown()
            client.destroy_node()
            recorder_node.destroy_node()
        finally:
            rclpy.try_shutdown()
    assert len(answered) >= PERIODS
    return bag


def test_recording_holds_the_run(recorded_bag):
    metadata = read_metadata(recorded_bag)
    assert '"kind": "step"' in metadata["terrain"]
    assert metadata["message_counts"]["/joint_commands"] >= PERIODS


def test_replay_reproduces_the_recorded_trajectory(recorded_bag):
    result = replay_commands(recorded_bag, [])
    assert result["commands_replayed"] >= PERIODS
    assert result["matched_samples"] >= PERIODS
    assert max(result["joint_position_max_rad"].values()) < 1e-9, result


def test_replay_on_a_changed_twin_shows_the_gap(recorded_bag):
    result = replay_commands(recorded_bag, ["friction=0.2", "actuator_latency_s=0.01"])
    assert result["matched_samples"] >= PERIODS
    assert max(result["joint_position_max_rad"].values()) > 1e-4, result
