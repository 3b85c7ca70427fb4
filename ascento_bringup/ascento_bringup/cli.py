"""``ascento bringup sim|robot`` and ``ascento demo`` (entry points of this package)."""
from __future__ import annotations

import argparse
import os
from pathlib import Path

from ascento_core.config import ConfigError

DEFAULT_FULL_DEMO_RENDER = "runs/demo/full_demo.png"
DEFAULT_SCRIPTED_DEMO_RENDER = "runs/demo/sim_demo.png"


def _say(text: str) -> None:
    print(f"[bringup] {text}", flush=True)


def _ros_environment() -> dict:
    """One ROS environment for every child (the same as the sim bridge's own launcher)."""
    from ascento_sim_bridge.launch import isolated_ros_environment

    env = isolated_ros_environment()
    if "ROS_DOMAIN_ID" not in env:  # kept from the caller's environment: say so explicitly
        env["ROS_DOMAIN_ID"] = os.environ["ROS_DOMAIN_ID"]
    return env


def _choose_actor(folder: str | None):
    """(ActorChoice or None, error text or None)."""
    from ascento_bringup.actors import ActorNotFoundError, actor_in, default_actor

    try:
        if folder:
            return actor_in(Path(folder)), None
        return default_actor(), None
    except (ActorNotFoundError, OSError) as error:
        return None, str(error)


def _load_config(path: str | None, assignments: list[str]):
    from ascento_bringup.settings import load_bringup_config, parse_overrides

    return load_bringup_config(path, parse_overrides(assignments))


def _print_config_help() -> int:
    from ascento_core.config import describe

    from ascento_bringup.settings import BringupConfig

    for key, kind, text in describe(BringupConfig):
        print(f"{key:32s} {kind:8s} {text}")
    return 0


def _run_supervised(children, config) -> int:
    from ascento_bringup.supervisor import Supervisor

    env = children[0].env if children else {}
    _say(f"{len(children)} processes, ROS_DOMAIN_ID={env.get('ROS_DOMAIN_ID')}, "
         f"ROS_AUTOMATIC_DISCOVERY_RANGE={env.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}; Ctrl-C stops "
         "all (policy first, motor side last)")
    result = Supervisor(children, settings=config.supervisor.settings()).run()
    return result.returncode


# ---- ascento bringup --------------------------------------------------------------------------

def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--actor", default=None, metavar="DIR",
                        help="actor folder (network + metadata.json); default: the one "
                        "models/actors/DEFAULT names, else the newest folder under "
                        "models/actors/ with a metadata.json")
    teleop = parser.add_mutually_exclusive_group()
    teleop.add_argument("--teleop-device", default=None, metavar="DEV",
                        help="joystick for the teleop node (default: teleop.yaml's device_path)")
    teleop.add_argument("--no-teleop", action="store_true", help="start no teleop node")
    parser.add_argument("--record", default=None, metavar="BAG",
                        help="also run the recorder into this new bag folder")
    parser.add_argument("--auto-start", action="store_true",
                        help="policy: STAND_UP as soon as the sensors are fresh (otherwise "
                        "teleop START or the policy/start service)")
    parser.add_argument("--shadow", action="store_true",
                        help="policy in SHADOW mode: runs on live data, never commands")
    parser.add_argument("--policy-set", dest="policy_overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a policy.yaml key (repeatable)")
    parser.add_argument("--bringup-config", default=None, metavar="FILE",
                        help="bringup YAML (default: ascento_bringup/config/bringup.yaml)")
    parser.add_argument("--bringup-set", dest="bringup_overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a bringup.yaml key, e.g. "
                        "supervisor.stop_pause_s=0.5")


def add_bringup_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "bringup", help="start and supervise the whole stack (sim or robot)",
        description="Starts the stack's processes, prefixes their output, stops all of them "
        "(policy first, motor side last) when an essential one exits or on Ctrl-C. Every "
        "child gets the same ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE.")
    sub = parser.add_subparsers(dest="bringup_target", metavar="TARGET", required=True)
    sim = sub.add_parser("sim", help="sim node + policy + teleop (+ recorder)",
                         description="The simulated robot (realtime by default) with the policy "
                         "node, the teleop node and optionally the recorder.")
    _add_common(sim)
    sim.add_argument("--lockstep", action="store_true",
                     help="lockstep sim; the policy (and recorder) on sim time")
    sim.add_argument("--terrain", default=None, metavar="KIND",
                     help="terrain kind (= --set terrain.kind=KIND; parameters with --set "
                     "terrain.params.NAME=VALUE)")
    sim.add_argument("--set", dest="sim_overrides", action="append", default=[],
                     metavar="KEY=VALUE", help="override a sim.yaml key (repeatable)")
    sim.add_argument("--render", default=None, metavar="FILE",
                     help="sim: write frames (.png contact sheet, .gif, .mp4)")
    sim.set_defaults(func=run_bringup_sim)
    robot = sub.add_parser("robot", help="CAN motor driver + policy + teleop (+ recorder)",
                           description="The real robot: the CAN motor driver (ascento can drive) "
                           "instead of the sim. The IMU driver is not started here: it must run "
                           "and publish 'imu' (sensor_msgs/Imu, docs/interfaces.md) in the same "
                           "ROS domain.")
    _add_common(robot)
    robot.add_argument("--can-config", default=None, metavar="FILE", help="CAN YAML")
    robot.add_argument("--can-interface", default=None,
                       help="python-can interface (socketcan, virtual, udp_multicast)")
    robot.set_defaults(func=run_bringup_robot)


def _policy_options(args, sim_time: bool):
    from ascento_bringup.stack import PolicyOptions

    choice, problem = _choose_actor(args.actor)
    if choice is None:
        _say(problem or "no actor under models/actors/ (a folder with a metadata.json); pass "
             "--actor DIR")
        return None
    _say(f"actor {choice.folder} ({choice.model_path.name})")
    return PolicyOptions(choice.model_path, sim_time=sim_time, auto_start=args.auto_start,
                         shadow=args.shadow, overrides=list(args.policy_overrides))


def run_bringup_sim(args) -> int:
    from ascento_bringup.stack import sim_stack

    try:
        config = _load_config(args.bringup_config, args.bringup_overrides)
    except ConfigError as error:
        _say(f"bad configuration: {error}")
        return 2
    policy = _policy_options(args, sim_time=args.lockstep)
    if policy is None:
        return 2
    overrides = [f"clock_mode={'lockstep' if args.lockstep else 'realtime'}"]
    if args.terrain:
        overrides.append(f"terrain.kind={args.terrain}")
    overrides += args.sim_overrides
    extra = ["--render", args.render] if args.render else None
    children = sim_stack(policy=policy, sim_overrides=overrides, teleop_device=args.teleop_device,
                         teleop=not args.no_teleop, record_bag=args.record,
                         env=_ros_environment(), sim_extra_args=extra)
    return _run_supervised(children, config)


def run_bringup_robot(args) -> int:
    from ascento_bringup.stack import robot_stack

    try:
        config = _load_config(args.bringup_config, args.bringup_overrides)
    except ConfigError as error:
        _say(f"bad configuration: {error}")
        return 2
    policy = _policy_options(args, sim_time=False)
    if policy is None:
        return 2
    _say("the IMU driver is not part of this bring-up: it must publish 'imu' in this ROS domain")
    children = robot_stack(policy=policy, can_config=args.can_config,
                           can_interface=args.can_interface, teleop_device=args.teleop_device,
                           teleop=not args.no_teleop, record_bag=args.record,
                           env=_ros_environment())
    return _run_supervised(children, config)


# ---- ascento demo -----------------------------------------------------------------------------

def add_demo_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo", help="the full stack in simulation: a step climbed by the shipped actor",
        description="Lockstep sim on a single 14 cm step, the policy node on sim time with the "
        "default shipped actor (models/actors/DEFAULT), a scripted teleop (hold, then a goal on "
        "top of the step, stair mode on) and a monitor that prints what the robot did and whether it "
        "reached the goal (exit code 0) or not. Without an actor it says so and runs the "
        "scripted balance demo instead (--scripted runs that one directly).")
    parser.add_argument("--scripted", action="store_true",
                        help="the scripted balance demo (no policy): sim + a balance controller "
                        "over DDS")
    parser.add_argument("--actor", default=None, metavar="DIR",
                        help="actor folder; default: the one models/actors/DEFAULT names, "
                        "else the newest")
    parser.add_argument("--config", default=None, metavar="FILE",
                        help="bringup YAML (default: ascento_bringup/config/bringup.yaml)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a bringup.yaml key, e.g. "
                        "demo.climb_s=15 (repeatable; --help-config lists them)")
    parser.add_argument("--policy-set", dest="policy_overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a policy.yaml key (repeatable)")
    parser.add_argument("--seed", type=int, default=None, help="sim seed (= --set demo.seed=N)")
    parser.add_argument("--render", default=None, metavar="FILE",
                        help=".png contact sheet, .gif, .mp4 or 'none' (default "
                        f"{DEFAULT_FULL_DEMO_RENDER}; scripted: {DEFAULT_SCRIPTED_DEMO_RENDER})")
    parser.add_argument("--render-fps", type=float, default=None, metavar="HZ",
                        help="frames per sim second (default: 1 for .png, 10 otherwise)")
    parser.add_argument("--seconds", type=float, default=10.0,
                        help="scripted demo only: sim time (default 10)")
    parser.add_argument("--push", action="store_true", help="scripted demo only: random pushes")
    parser.add_argument("--help-config", action="store_true",
                        help="list every bringup.yaml key and exit")
    parser.set_defaults(func=run_demo)


def _run_scripted(args) -> int:
    from ascento_sim_bridge.cli import run_demo as run_scripted_demo

    scripted = argparse.Namespace(
        seconds=args.seconds, seed=0 if args.seed is None else args.seed,
        render=args.render if args.render is not None else DEFAULT_SCRIPTED_DEMO_RENDER,
        render_fps=args.render_fps, push=args.push)
    return run_scripted_demo(scripted)


def _render_args(render: str, fps: float | None) -> list[str]:
    if render in ("", "none"):
        return []
    path = Path(render)
    rate = fps or (1.0 if path.suffix.lower() == ".png" else 10.0)
    return ["--render", str(path), "--render-fps", str(rate)]


def run_demo(args) -> int:
    from ascento_bringup.stack import demo_stack

    if args.help_config:
        return _print_config_help()
    if args.scripted:
        return _run_scripted(args)
    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"demo.seed={args.seed}")
    try:
        config = _load_config(args.config, overrides)
    except ConfigError as error:
        _say(f"bad configuration: {error}")
        return 2
    choice, problem = _choose_actor(args.actor)
    if choice is None and args.actor:
        _say(f"cannot use --actor {args.actor}: {problem}")
        return 2
    if choice is None:
        _say((problem + "; " if problem else "no actor under models/actors/ (no folder with a "
              "metadata.json); ") + "falling back to the scripted balance demo (no policy)")
        return _run_scripted(args)
    demo = config.demo
    _say(f"full-stack demo: actor {choice.folder} ({choice.model_path.name}); a "
         f"{demo.step_height_m * 100:.0f} cm step at x={demo.step_x_m} m, spawn x={demo.spawn_x_m} "
         f"m, goal ({demo.goal_x_m}, {demo.goal_y_m}) m on top; hold {demo.hold_s} s, then "
         f"climb for up to {demo.climb_s} s (sim time, lockstep)")
    render = args.render if args.render is not None else DEFAULT_FULL_DEMO_RENDER
    children = demo_stack(demo=demo, model_path=choice.model_path, bringup_config=args.config,
                          bringup_overrides=overrides, policy_overrides=args.policy_overrides,
                          env=_ros_environment(),
                          sim_extra_args=_render_args(render, args.render_fps))
    return _run_supervised(children, config)
