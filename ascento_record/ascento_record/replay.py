"""Replay a recorded run against the simulated robot (hardware-in-the-loop replay).

``commands`` mode (open loop): the recorded ``joint_commands`` are sent, one per control
period in recorded order, to a lockstep sim node started on the recorded terrain; the replayed
joint trajectory is compared with the recorded ``joint_states`` period by period. For a
recording of the real robot, the difference is the sim-to-real gap of the twin under the same
commands; for a recording of the sim itself, lockstep determinism makes it zero.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ascento_core.joint_command import CommandRejected, JointCommand, parse_joint_command
from ascento_core.robot import RobotSpec, load_robot
from ascento_record.bag import BagError, read_bag, read_metadata


@dataclass
class Recording:
    commands: list[JointCommand]  # in recorded order, one per control period
    command_stamps_ns: np.ndarray
    state_stamps_ns: np.ndarray
    joint_positions_rad: np.ndarray  # (N, joints) in joint order
    terrain: dict | None
    rejected: int


def load_recording(path: Path, robot: RobotSpec) -> Recording:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    commands, command_stamps, state_stamps, positions = [], [], [], []
    rejected = 0
    for message in read_bag(path, ["/joint_commands", "/joint_states"]):
        msg = deserialize_message(message.raw, JointState)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if message.topic == "/joint_commands":
            try:
                commands.append(parse_joint_command(msg.name, msg.position, msg.velocity,
                                                    msg.effort, robot))
                command_stamps.append(stamp)
            except CommandRejected:
                rejected += 1  # the motors rejected it during the run too
        else:
            order = [list(msg.name).index(n) for n in robot.joint_names]
            positions.append(np.asarray(msg.position)[order])
            state_stamps.append(stamp)
    if not commands:
        raise BagError(f"{path}: no valid joint_commands recorded: nothing to replay")
    terrain = read_metadata(path).get("terrain")
    return Recording(commands, np.array(command_stamps), np.array(state_stamps),
                     np.array(positions).reshape(-1, robot.num_joints),
                     json.loads(terrain) if terrain else None, rejected)


def sim_overrides(recording: Recording) -> list[str]:
    """--set options that rebuild the recorded terrain and spawn in a lockstep sim."""
    sets = ["clock_mode=lockstep"]
    terrain = recording.terrain
    if terrain:
        sets.append(f"terrain.kind={terrain['kind']}")
        for key, value in (terrain.get("params") or {}).items():
            sets.append(f"terrain.params.{key}={json.dumps(value)}")
        if "seed" in terrain:
            sets.append(f"seed={terrain['seed']}")
    return sets


def compare(recording: Recording, replay_stamps_ns: np.ndarray, replay_positions: np.ndarray,
            robot: RobotSpec) -> dict:
    """Joint position error between recording and replay, period by period from the first
    command (both time axes relative to their first command)."""
    recorded_t = recording.state_stamps_ns - recording.command_stamps_ns[0]
    replay_t = replay_stamps_ns - replay_stamps_ns[0]
    errors = []
    for t, q in zip(replay_t, replay_positions):
        index = int(np.searchsorted(recorded_t, t))
        if index < len(recorded_t) and recorded_t[index] == t:
            errors.append(q - recording.joint_positions_rad[index])
    if not errors:
        return {"matched_samples": 0}
    errors = np.abs(np.array(errors))
    return {
        "matched_samples": len(errors),
        "joint_position_rms_rad": dict(zip(robot.joint_names, np.sqrt((errors ** 2).mean(0)).round(6).tolist())),
        "joint_position_max_rad": dict(zip(robot.joint_names, errors.max(0).round(6).tolist())),
    }


def replay_commands(bag: Path, extra_sets: list[str], timeout_s: float = 120.0) -> dict:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from ascento_sim_bridge.client import ControllerClient
    from ascento_sim_bridge.launch import SimProcess, spin_until

    robot = load_robot()
    recording = load_recording(bag, robot)
    duration_s = len(recording.commands) * 0.02 + 0.1
    sets = sim_overrides(recording) + list(extra_sets)
    replayed_stamps, replayed_positions = [], []
    queue = list(recording.commands)

    def controller(reading):
        replayed_stamps.append(reading.stamp_ns)
        replayed_positions.append(reading.joint_position_rad.copy())
        return queue.pop(0) if queue else JointCommand.damping(robot)

    with SimProcess(sets, duration_s=duration_s) as sim:
        rclpy.init()
        client = None
        try:
            client = ControllerClient(robot, controller, node_name="ascento_replay")
            executor = SingleThreadedExecutor()
            executor.add_node(client)
            spin_until(executor, lambda: not queue, timeout_s=timeout_s, sim=sim)
            executor.shutdown()
        finally:
            if client is not None:
                client.destroy_node()
            rclpy.try_shutdown()
        if queue:
            raise RuntimeError(f"replay stopped with {len(queue)} of {len(recording.commands)} "
                               f"commands left; sim log: {sim.log()[-2000:]}")
    n = len(recording.commands)
    result = {"bag": str(bag), "commands_replayed": n, "rejected_in_recording": recording.rejected,
              "sim_overrides": sets}
    result.update(compare(recording, np.array(replayed_stamps[:n]), np.array(replayed_positions[:n]), robot))
    return result


def run(args) -> int:
    try:
        result = replay_commands(Path(args.bag), args.overrides, args.timeout)
    except (BagError, RuntimeError) as error:
        print(f"ascento replay: {error}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result))
    else:
        print(f"replayed {result['commands_replayed']} commands from {result['bag']}")
        for joint, rms in result.get("joint_position_rms_rad", {}).items():
            print(f"  {joint:12s} rms {rms:.6f} rad   max {result['joint_position_max_rad'][joint]:.6f} rad")
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "replay", help="replay a recorded run's joint commands against the lockstep sim",
        description="Open-loop hardware-in-the-loop replay: starts a lockstep sim node on the "
        "recorded terrain, sends the recorded joint_commands period by period and reports the "
        "joint position error against the recorded joint_states.")
    parser.add_argument("bag", help="rosbag2 folder written by 'ascento record'")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="extra sim config override (repeatable), e.g. friction=0.5")
    parser.add_argument("--timeout", type=float, default=120.0, help="wall-time limit, s")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)
