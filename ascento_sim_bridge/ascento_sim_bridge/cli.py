"""``ascento sim``, ``ascento demo`` and ``ascento bench sim`` (entry points of this package)."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

DEMO_HEIGHT_SCHEDULE = ((0.0, 1.0), (3.0, 1.0), (4.0, 0.75), (7.0, 0.75), (8.0, 1.0))


# ---- ascento sim ------------------------------------------------------------------------------

def add_sim_parser(subparsers) -> None:
    from ascento_sim_bridge.node import build_arg_parser

    parser = subparsers.add_parser(
        "sim", help="run the simulated robot node (the real robot's ROS interfaces)",
        description="Simulated Ascento: imu, joint_states, joint_commands, sim_ground_truth/*, "
        "sim/reset, /clock in lockstep (docs/interfaces.md). Config: "
        "ascento_sim_bridge/config/sim.yaml; --help-config lists every key.")
    build_arg_parser(parser)
    parser.add_argument("--clock", choices=("realtime", "lockstep"), default=None,
                        help="clock mode (= --set clock_mode=...)")
    parser.add_argument("--terrain", default=None, help="terrain kind (= --set terrain.kind=...)")
    parser.add_argument("--seed", type=int, default=None, help="seed (= --set seed=...)")
    parser.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                        help="ROS arguments, e.g. --ros-args -r __ns:=/ascento")
    parser.set_defaults(func=run_sim)


def run_sim(args) -> int:
    from ascento_sim_bridge import node

    argv = []
    if args.config:
        argv += ["--config", args.config]
    for key, value in (("clock_mode", args.clock), ("terrain.kind", args.terrain),
                       ("seed", args.seed)):
        if value is not None:
            argv += ["--set", f"{key}={value}"]
    for assignment in args.overrides:
        argv += ["--set", assignment]
    if args.duration is not None:
        argv += ["--duration", str(args.duration)]
    if args.render:
        argv += ["--render", args.render, "--render-fps", str(args.render_fps)]
    if args.viewer:
        argv.append("--viewer")
    if args.help_config:
        argv.append("--help-config")
    if args.ros_args:
        argv += ["--ros-args", *args.ros_args]
    return node.main(argv)


# ---- ascento demo -----------------------------------------------------------------------------

def run_demo(args) -> int:
    """The scripted balance demo (``ascento demo --scripted``, ascento_bringup); ``args`` needs
    seconds, seed, render, render_fps and push."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor

    from ascento_core.robot import load_robot
    from ascento_sim_bridge.client import ControllerClient
    from ascento_sim_bridge.controllers import BalanceController, base_pitch_rad
    from ascento_sim_bridge.launch import SimProcess, isolated_ros_environment, spin_until
    from ascento_sim_bridge.node import SENSOR_QOS, stamp_ns_of

    env = isolated_ros_environment()
    os.environ.update(env)
    robot = load_robot()
    overrides = ["clock_mode=lockstep", f"seed={args.seed}"]
    if args.push:
        overrides.append("pushes.enabled=true")
    extra = []
    render = None if args.render in ("", "none") else Path(args.render)
    if render is not None:
        fps = args.render_fps or (1.0 if render.suffix.lower() == ".png" else 10.0)
        extra = ["--render", str(render), "--render-fps", str(fps)]
    controller = BalanceController(robot, height_schedule=DEMO_HEIGHT_SCHEDULE)
    truth: dict[int, tuple] = {}
    print(f"[demo] sim node in its own process, lockstep, seed {args.seed}, ROS_DOMAIN_ID="
          f"{os.environ.get('ROS_DOMAIN_ID')}; scripted balance client over DDS", flush=True)
    with SimProcess(overrides, duration_s=args.seconds, extra_args=extra, env=env) as sim:
        rclpy.init()
        try:
            client = ControllerClient(robot, controller, lockstep=True)

            def on_odom(msg: Odometry) -> None:
                p, q = msg.pose.pose.position, msg.pose.pose.orientation
                v = msg.twist.twist.linear
                truth[stamp_ns_of(msg.header.stamp)] = (p.x, p.y, p.z, q.w, q.x, q.y, q.z, v.x)

            client.create_subscription(Odometry, "sim_ground_truth/odom", on_odom, SENSOR_QOS)
            executor = EventsExecutor()
            executor.add_node(client)
            finished = spin_until(executor, lambda: not sim.running(),
                                  timeout_s=60.0 + 20.0 * args.seconds, sim=sim)
            rtf = client.realtime_factor()
            client.destroy_node()
        finally:
            rclpy.try_shutdown()
        if not finished:
            sim.stop()
        summary = sim.summary()
        log = sim.log()
    if not truth:
        print("[demo] no ground truth received; sim log:\n" + log, file=sys.stderr)
        return 1
    stamps = sorted(truth)
    print(f"{'t s':>5} {'knee':>5} {'x m':>7} {'z m':>6} {'pitch deg':>9} {'v m/s':>6}")
    upright = True
    for stamp in stamps:
        x, _, z, qw, qx, qy, qz, vx = truth[stamp]
        quat = np.array([qw, qx, qy, qz])
        pitch = math.degrees(base_pitch_rad(quat))
        if abs(pitch) > 60 or z < 0.2:
            upright = False
        t = stamp * 1e-9
        if abs(t / 0.5 - round(t / 0.5)) < 1e-6:
            print(f"{t:5.1f} {controller.knee_scale(t):5.2f} {x:7.3f} {z:6.3f} {pitch:9.1f} "
                  f"{vx:6.2f}")
    heights = [truth[s][2] for s in stamps]
    print(f"[demo] {'stayed upright' if upright else 'FELL'}; base height {min(heights):.3f}.."
          f"{max(heights):.3f} m; lockstep {rtf:.1f} x realtime; sim: "
          f"{summary.get('accepted', '?')} commands accepted, "
          f"{summary.get('lockstep_timeouts', '?')} lockstep timeouts, "
          f"{summary.get('rejected_total', '?')} rejected")
    for line in log.splitlines():
        if line.startswith("ascento_sim: wrote"):
            print("[demo] " + line.split(": ", 1)[1])
    return 0 if upright else 1


# ---- ascento bench sim ------------------------------------------------------------------------

def add_bench_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "sim", help="lockstep realtime factor and realtime pacing error of the sim node",
        description="lockstep_rtf: sim seconds per wall second with the sim node in its own "
        "process and a minimal controller (hold pose, subscribing joint_states) answering "
        "every period over DDS; lockstep_rtf_imu_and_joint_states: the same controller "
        "subscribing imu as well, as the policy node does. realtime_period_error_ms_*: wall "
        "time of each control period start minus its deadline, realtime mode. Figures depend "
        "on the machine's load: the load average is printed with them.")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--seconds", type=float, default=20.0,
                        help="lockstep sim seconds (default 20)")
    parser.add_argument("--realtime-seconds", type=float, default=5.0,
                        help="realtime run length, s (default 5)")
    parser.add_argument("--cpu-latency-us", type=int, default=0,
                        help="the sim node's cpu_latency_us for every run (default 0: idle CPUs "
                        "poll, so a DDS message does not wait for a halted CPU to wake up; -1 = "
                        "leave the system's idle states). Unless -1, the lockstep pair is also "
                        "run with -1 and reported as *_cpu_idle_default")
    parser.set_defaults(func=run_bench)


def _drive(robot, overrides, seconds, lockstep: bool, env, use_imu: bool = False
           ) -> tuple[float, dict, int]:
    import rclpy
    from rclpy.experimental import EventsExecutor

    from ascento_sim_bridge.client import ControllerClient
    from ascento_sim_bridge.controllers import HoldController
    from ascento_sim_bridge.launch import SimProcess, spin_until

    with SimProcess(overrides, duration_s=seconds, env=env) as sim:
        rclpy.init()
        try:
            client = ControllerClient(robot, HoldController(robot), lockstep=lockstep,
                                      use_imu=use_imu)
            executor = EventsExecutor()
            executor.add_node(client)
            spin_until(executor, lambda: not sim.running(), timeout_s=60.0 + 5.0 * seconds,
                       sim=sim)
            rtf, answered = client.realtime_factor(), client.answered
            client.destroy_node()
        finally:
            rclpy.try_shutdown()
        sim.stop()
        return rtf, sim.summary(), answered


def run_bench(args) -> int:
    from ascento_core.joint_command import JointCommand
    from ascento_core.realtime import check_cpu_latency_us
    from ascento_core.robot import load_robot
    from ascento_sim_bridge.config import load_sim_config
    from ascento_sim_bridge.launch import isolated_ros_environment
    from ascento_sim_bridge.sim_core import SimRobot

    problem = check_cpu_latency_us(args.cpu_latency_us)
    if problem:
        print(f"ascento bench sim: --cpu-latency-us {problem}", file=sys.stderr)
        return 2

    env = isolated_ros_environment()
    os.environ.update(env)
    robot = load_robot()
    load_before = os.getloadavg()[0]

    sim = SimRobot(load_sim_config())
    command = JointCommand.hold(robot)
    start = time.perf_counter()
    for _ in range(int(10.0 * sim.config.control_rate_hz)):
        sim.submit_command(command)
        sim.step_period()
    physics_rtf = 10.0 / (time.perf_counter() - start)

    latency = [f"cpu_latency_us={args.cpu_latency_us}"]
    lockstep_set = ["clock_mode=lockstep", *latency]
    lockstep_rtf, lockstep, answered = _drive(robot, lockstep_set, args.seconds, True, env)
    imu_rtf, imu_lockstep, _ = _drive(robot, lockstep_set, args.seconds, True, env,
                                      use_imu=True)
    _, realtime, _ = _drive(robot, ["clock_mode=realtime", *latency], args.realtime_seconds,
                            False, env)
    default_idle = {}
    if args.cpu_latency_us != -1:
        default_set = ["clock_mode=lockstep", "cpu_latency_us=-1"]
        default_idle = {
            "lockstep_rtf_cpu_idle_default": _drive(robot, default_set, args.seconds, True,
                                                    env)[0],
            "lockstep_rtf_imu_and_joint_states_cpu_idle_default": _drive(
                robot, default_set, args.seconds, True, env, use_imu=True)[0],
        }
    figures = {
        "lockstep_rtf": lockstep_rtf,
        "lockstep_sim_seconds": args.seconds,
        "lockstep_periods_answered": answered,
        "lockstep_timeouts": lockstep.get("lockstep_timeouts"),
        "lockstep_stale_commands": lockstep.get("stale_commands"),
        "lockstep_rtf_imu_and_joint_states": imu_rtf,
        "lockstep_timeouts_imu_and_joint_states": imu_lockstep.get("lockstep_timeouts"),
        "realtime_period_error_ms_p50": realtime.get("period_error_ms_p50"),
        "realtime_period_error_ms_p99": realtime.get("period_error_ms_p99"),
        "realtime_period_error_ms_max": realtime.get("period_error_ms_max"),
        "realtime_seconds": args.realtime_seconds,
        "cpu_latency_us": args.cpu_latency_us,
        "cpu_latency_request": lockstep.get("cpu_latency_request"),
        **default_idle,
        "physics_only_rtf": physics_rtf,
        "sensor_rate_hz": sim.config.sensor_rate_hz,
        "control_rate_hz": sim.config.control_rate_hz,
        "load_average_1min_before": load_before,
        "cpu_count": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key:34s} {value:.3f}" if isinstance(value, float) else f"{key:34s} {value}")
    ok = figures["lockstep_timeouts"] is not None and figures["realtime_period_error_ms_p99"] \
        is not None
    return 0 if ok else 1
