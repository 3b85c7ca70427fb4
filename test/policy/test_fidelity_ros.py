"""Sim-to-deployment fidelity, end to end over DDS in lockstep with the sim node.

The sim node, the policy node and a recorder share one executor, so the run is deterministic.
For every control period the recorder keeps the observation the policy node published; the
sim's state at that period start is snapshot and handed to the training environment's
``observation_from_state``. Both must be the same vector, term by term.
"""
import copy
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float32MultiArray

from ascento_core.math3d import quat_from_yaw, quat_rotate, yaw_from_quat
from ascento_core.observation import observation_labels
from ascento_core.qos import rclpy_profile
from ascento_policy.node import COMMAND_QOS, LATCHED_QOS, build_node
from ascento_policy.settings import load_settings

pytestmark = pytest.mark.ros
GOAL_IN_BASE_YAW = np.array([0.6, -0.3])  # teleop goal relative to the robot, m
HEADING_ERROR = 0.2
HEIGHT_M = 0.42
STAND_UP_S = 0.1
SIM_SECONDS = 0.8


def snapshot(sim):
    data = copy.copy(sim.data)
    mujoco.mj_forward(sim.model, data)
    return data


def training_observation(model, data, previous, last_action):
    from ascento_train.env import JointIndexing, observation_from_state
    from ascento_core.robot import load_robot

    idx = JointIndexing.from_model(model, load_robot())
    base_xy = np.array(data.qpos[:2])
    yaw = float(yaw_from_quat(np.array(data.sensor("imu_quat").data)))
    offset = quat_rotate(quat_from_yaw(np.array(yaw)), np.array([*GOAL_IN_BASE_YAW, 0.0]))[:2]
    previous_q = data.qpos[idx.qpos] if previous is None else previous.qpos[idx.qpos]
    return observation_from_state(model, data, goal_xy=base_xy + offset,
                                  goal_yaw=yaw + HEADING_ERROR, height_command_m=HEIGHT_M,
                                  stair_mode=1.0, last_action=last_action,
                                  previous_joint_positions=np.array(previous_q))


def test_policy_observation_equals_training_observation(tmp_path):
    export = pytest.importorskip("ascento_train.export")
    sim_config = pytest.importorskip("ascento_sim_bridge.config")
    from ascento_sim_bridge.node import SimNode
    from rclpy.executors import SingleThreadedExecutor

    contract = export.export_random_actor(tmp_path, seed=1)
    rclpy.init()
    sim = policy = recorder = None
    try:
        sim = SimNode(sim_config.load_sim_config(overrides={"clock_mode": "lockstep"}),
                      frame_hook=lambda s: states.append(snapshot(s)))
        settings = load_settings(overrides={
            "auto_start": True,
            "safety": {"stand_up_time_s": STAND_UP_S, "tilt_limit_rad": 3.15,
                       "teleop_hold_after_s": 100.0, "teleop_stop_after_s": 200.0}})
        policy = build_node(settings, model_path=tmp_path / "actor.onnx",
                            parameter_overrides=[Parameter("use_sim_time", value=True)])
        assert policy.fingerprint == contract.fingerprint
        recorder = rclpy.create_node("fidelity_recorder")
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        # policy/observation and policy/action are published with the BEST_EFFORT sensor profile
        deep_sensor = rclpy_profile("sensor", depth=1000)
        observations, actions, commands = [], [], []
        recorder.create_subscription(Float32MultiArray, "policy/observation",
                                     lambda m: observations.append(np.array(m.data)), deep_sensor)
        recorder.create_subscription(Float32MultiArray, "policy/action",
                                     lambda m: actions.append(np.array(m.data)), deep_sensor)
        recorder.create_subscription(JointState, "joint_commands", lambda m: commands.append(
            m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), deep)
        goal_pub = recorder.create_publisher(PoseStamped, "goal_pose", COMMAND_QOS)
        stair_pub = recorder.create_publisher(Bool, "stair_mode", LATCHED_QOS)
        executor = SingleThreadedExecutor()
        for node in (sim, policy, recorder):
            executor.add_node(node)
        goal = PoseStamped()
        goal.pose.position.x, goal.pose.position.y = (float(v) for v in GOAL_IN_BASE_YAW)
        goal.pose.position.z = HEIGHT_M
        goal.pose.orientation.w = float(np.cos(HEADING_ERROR / 2))
        goal.pose.orientation.z = float(np.sin(HEADING_ERROR / 2))
        ready = lambda: (sim.joint_state_pub.get_subscription_count() >= 1  # noqa: E731
                         and sim.imu_pub.get_subscription_count() >= 1
                         and policy.command_pub.get_subscription_count() >= 2
                         and policy.observation_pub.get_subscription_count() >= 1
                         and policy.action_pub.get_subscription_count() >= 1
                         and goal_pub.get_subscription_count() >= 1
                         and stair_pub.get_subscription_count() >= 1)
        for _ in range(500):
            if ready():
                break
            executor.spin_once(timeout_sec=0.01)
        assert ready(), "discovery did not complete"
        stair_pub.publish(Bool(data=True))
        goal_pub.publish(goal)
        for _ in range(50):
            executor.spin_once(timeout_sec=0.01)
        assert policy._teleop_received_s is not None and policy._teleop.stair_mode
        states = [snapshot(sim.sim)]
        sim.run(executor, duration_s=SIM_SECONDS)
        periods = round(SIM_SECONDS / 0.02)
        for _ in range(2000):  # the recorder's messages queued behind the lockstep ones
            if min(len(observations), len(actions), len(commands)) >= periods:
                break
            executor.spin_once(timeout_sec=0.01)
        assert sim.stats.lockstep_timeouts == 0
        assert commands[:periods] == [k * 20_000_000 for k in range(periods)]
        assert len(observations) >= periods and len(actions) >= periods
        transitions = {t.state.value: t.time_s for t in policy.controller.safety.transitions}
        running_s = transitions["RUNNING"]
        assert running_s < SIM_SECONDS / 2, transitions
        assert policy.controller.safety.state.value == "RUNNING"
        labels = observation_labels()
        model = sim.sim.model
        for k in range(periods):
            time_s = k * 0.02
            last_action = np.clip(actions[k - 1], -contract.action_clip, contract.action_clip) \
                if time_s > running_s + 1e-9 else np.zeros(6)
            expected = training_observation(model, states[k], states[k - 1] if k else None,
                                            last_action)
            difference = np.abs(observations[k] - expected)
            worst = int(np.argmax(difference))
            assert difference[worst] < 2e-5, (
                f"period {k} (t={time_s:.2f} s): {labels[worst]} node {observations[k][worst]} "
                f"vs training {expected[worst]}")
        # The policy really acted: running ticks fed non-zero actions back.
        assert np.any(observations[periods - 1][-6:] != 0)
    finally:
        # Destroyed before shutdown: a latched stair_mode=True writer left to the context's
        # teardown reached the next test's policy node in 2 of 5 runs (stair mode on over flat
        # ground, the robot ended 0.4-0.5 m short of its goal).
        for node in (recorder, policy, sim):
            if node is not None:
                node.destroy_node()
        rclpy.try_shutdown()


def shipped_actors() -> list[Path]:
    """Trained actors under models/actors/<name>/ (random test exports say so and are skipped)."""
    import json

    from ascento_core.paths import models_dir

    found = []
    for metadata in sorted((models_dir() / "actors").glob("*/metadata.json")):
        training = json.loads(metadata.read_text()).get("training", {})
        if "random" in str(training.get("note", "")):
            continue
        for name in ("actor.onnx", "policy.onnx", "actor.pt", "policy.pt"):
            if (metadata.parent / name).is_file():
                found.append(metadata.parent / name)
                break
    return found


GOAL_WORLD = np.array([1.5, 0.0])


# Shipped actors that turn in place at ~14 rad/s (docs/training.md, "Known defect"): through the
# stack the policy node's spin watchdog must stop them; every other actor must reach the goal.
SPINNING_ACTORS = {"ascento_stairs_v7", "ascento_stairs_v8", "ascento_stairs_v9"}


@pytest.mark.slow
@pytest.mark.parametrize("actor", shipped_actors() or [pytest.param(None, marks=pytest.mark.skip(
    reason="no trained actor ships under models/actors/ yet"))])
def test_trained_actor_reaches_its_goal_through_the_stack(actor):
    """Flat ground, goal 1.5 m ahead; teleop = the goal relative to the robot from ground truth
    (what an operator steering at a fixed target does). Success as in the paper: within 0.2 m
    at the end of a 6 s episode."""
    sim_config = pytest.importorskip("ascento_sim_bridge.config")
    from nav_msgs.msg import Odometry
    # The EventsExecutor, as the nodes' own main()s: with SingleThreadedExecutor spun from the
    # lockstep loop, the teleop node's odom callback was starved in 2 of 3 runs (0 of 100 taken).
    from rclpy.experimental import EventsExecutor

    from ascento_sim_bridge.node import SENSOR_QOS, SimNode

    rclpy.init()
    try:
        sim = SimNode(sim_config.load_sim_config(overrides={"clock_mode": "lockstep"}))
        policy = build_node(load_settings(overrides={
            "auto_start": True, "safety": {"stand_up_time_s": 0.5}}), model_path=actor,
            parameter_overrides=[Parameter("use_sim_time", value=True)])
        teleop = rclpy.create_node("goal_teleop")
        goal_pub = teleop.create_publisher(PoseStamped, "goal_pose", COMMAND_QOS)
        # Flat ground: stair mode off, said explicitly as the teleop node does (latched).
        stair_pub = teleop.create_publisher(Bool, "stair_mode", LATCHED_QOS)
        stair_pub.publish(Bool(data=False))
        final = {}

        def on_odom(msg):
            p, q = msg.pose.pose.position, msg.pose.pose.orientation
            yaw = float(yaw_from_quat(np.array([q.w, q.x, q.y, q.z])))
            rel = quat_rotate(quat_from_yaw(np.array(-yaw)),
                              np.array([GOAL_WORLD[0] - p.x, GOAL_WORLD[1] - p.y, 0.0]))
            goal = PoseStamped()
            goal.pose.position.x, goal.pose.position.y = float(rel[0]), float(rel[1])
            goal.pose.position.z = 0.42
            goal.pose.orientation.w = 1.0
            goal_pub.publish(goal)
            final["xy"] = np.array([p.x, p.y])
            final["odom"] = final.get("odom", 0) + 1

        odom_sub = teleop.create_subscription(Odometry, "sim_ground_truth/odom", on_odom,
                                              SENSOR_QOS)
        goal_sub = next(s for s in policy.subscriptions if s.topic_name.endswith("goal_pose"))
        executor = EventsExecutor()
        for node in (sim, policy, teleop):
            executor.add_node(node)
        # Both ends of every link: a writer can see its reader before the reader accepts the
        # writer, and best-effort samples sent in between are lost; lockstep at 20x realtime
        # sends a whole run's ground truth in that window.
        for _ in range(500):
            if sim.joint_state_pub.get_subscription_count() and \
                    policy.command_pub.get_subscription_count() and \
                    sim.odom_pub.get_subscription_count() and odom_sub.get_publisher_count() and \
                    goal_pub.get_subscription_count() and goal_sub.get_publisher_count():
                break
            executor.spin_once(timeout_sec=0.01)
        sim.run(executor, duration_s=6.5)
        assert final.get("odom", 0) > 100, f"ground truth samples received: {final}"
        distance = float(np.linalg.norm(final["xy"] - GOAL_WORLD))
        transitions = [f"{t.time_s:.2f} s {t.text}" for t in policy.controller.safety.transitions]
        if Path(actor).parent.name in SPINNING_ACTORS:
            assert policy.controller.safety.state.value == "DAMPING", transitions
            assert transitions[-1].endswith("(spinning)"), transitions
            assert policy.controller.safety.counters.faults["spin"] == 1
            return
        assert policy.controller.safety.state.value == "RUNNING", transitions
        assert not policy._teleop.stair_mode, "stair mode was on over flat ground"
        assert distance < 0.2, f"ended {distance:.2f} m from the goal"
    finally:
        rclpy.try_shutdown()
