"""``ascento policy``: run the policy node (or only check an actor with --check)."""
from __future__ import annotations

import argparse
import json
import sys


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(prog="ascento policy")
    parser.description = ("Run an exported actor at its contract's rate behind the safety state "
                          "machine (docs/policy.md). ROS arguments follow --ros-args, e.g. "
                          "'--ros-args -p use_sim_time:=true' for lockstep with the sim.")
    parser.add_argument("--config", default=None,
                        help="policy YAML (default: ascento_policy/config/policy.yaml)")
    parser.add_argument("--model", default=None, help="actor file (.pt TorchScript or .onnx); "
                        "overrides policy.model_path")
    parser.add_argument("--metadata", default=None,
                        help="metadata.json (default: beside the model)")
    parser.add_argument("--shadow", action="store_true",
                        help="SHADOW mode: run on live data, never command")
    parser.add_argument("--auto-start", action="store_true",
                        help="STAND_UP as soon as the sensors are fresh")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a config key, e.g. "
                        "safety.tilt_limit_rad=0.7 (value parsed as YAML; repeatable)")
    parser.add_argument("--sim-time", action="store_true",
                        help="run on sim time (/clock): lockstep with the sim node "
                        "(= --ros-args -p use_sim_time:=true)")
    parser.add_argument("--namespace", default=None,
                        help="ROS namespace of the robot (= --ros-args -r __ns:=NS)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S seconds of wall time")
    parser.add_argument("--check", action="store_true",
                        help="load the actor, run every startup check, print the contract "
                        "fingerprint and exit (0 = it would run)")
    parser.add_argument("--help-config", action="store_true",
                        help="list every config key with its help text and exit")
    return parser


def parse_overrides(items: list[str]) -> dict:
    import yaml

    from ascento_core.config import ConfigError, deep_merge

    result: dict = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE")
        key, value = item.split("=", 1)
        nested: dict = {}
        cursor = nested
        parts = key.strip().split(".")
        for part in parts[:-1]:
            cursor = cursor.setdefault(part, {})
        cursor[parts[-1]] = yaml.safe_load(value)
        result = deep_merge(result, nested)
    return result


def recorded_spinning_rate(evaluation) -> float | None:
    """The largest share of spinning trials over the paper-protocol cells of an actor's
    evaluation record (metadata.json), or None when it was recorded without the measurement."""
    cells = evaluation.get("cells", []) if isinstance(evaluation, dict) else []
    rates = [c["spinning_rate"] for c in cells if "spinning_rate" in c]
    return max(rates) if rates else None


def run_cli(argv: list[str]) -> int:
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    args = build_parser().parse_args(own)
    return run_args(args, ros_args)


def run_args(args, ros_args: list[str]) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from ascento_core.callback_guard import init_ros
    from ascento_core.config import ConfigError, describe
    from ascento_core.contract import ContractError
    from ascento_core.robot import load_robot
    from ascento_policy.model import ModelMismatchError, load_actor
    from ascento_policy.node import build_node, resolve_model_path, spin
    from ascento_policy.settings import PolicySettings, load_settings

    if args.help_config:
        for key, kind, text in describe(PolicySettings):
            print(f"{key:40s} {kind:8s} {text}")
        return 0
    try:
        overrides = parse_overrides(args.overrides)
        if args.model:
            overrides["model_path"] = args.model
        if args.metadata:
            overrides["metadata_path"] = args.metadata
        if args.shadow:
            overrides["mode"] = "shadow"
        if args.auto_start:
            overrides["auto_start"] = True
        settings = load_settings(args.config, overrides)
    except ConfigError as error:
        print(f"ascento policy: bad configuration: {error}", file=sys.stderr)
        return 2
    if args.check:
        try:
            actor = load_actor(resolve_model_path(settings.model_path), load_robot(),
                               settings.metadata_path or None, settings.warmup_inferences)
        except (ContractError, ModelMismatchError) as error:
            print(f"ascento policy: {error}", file=sys.stderr)
            return 1
        spinning = recorded_spinning_rate(actor.contract.evaluation)
        print(json.dumps({"fingerprint": actor.fingerprint, "network": actor.network.kind,
                          "observation_size": actor.contract.observation_size,
                          "action_size": actor.contract.action_size,
                          "control_period_s": actor.contract.control_period_s,
                          "warmup_ms": round(actor.warmup_ms, 2),
                          "spinning_rate_in_evaluation": spinning}))
        if spinning is None:
            print("ascento policy: warning: the actor's evaluation record has no spinning "
                  "measurement (evaluated before 2026-12-18); the spin watchdog "
                  f"(safety.max_yaw_rate_rad_s = {settings.safety.max_yaw_rate_rad_s:g}) "
                  "is the guard", file=sys.stderr)
        elif spinning > 0.1:
            print(f"ascento policy: warning: in its evaluation {100 * spinning:.0f} % of the "
                  "trials of a cell turned faster than 2 rad/s on average: this actor spins; "
                  "do not run it on a robot", file=sys.stderr)
        return 0
    extra = []
    if args.sim_time:
        extra += ["-p", "use_sim_time:=true"]
    if args.namespace:
        extra += ["-r", f"__ns:={args.namespace}"]
    if extra and not ros_args:
        ros_args = ["--ros-args"]
    if settings.realtime_thread_priority > 0:
        from ascento_policy.loop_timing import tune_realtime_thread

        # Before rclpy.init, so that the DDS threads inherit it (no priority inversion).
        for note in tune_realtime_thread(settings.realtime_thread_priority):
            print(f"ascento policy: realtime: {note}", file=sys.stderr)
    init_ros(args=["ascento_policy", *ros_args, *extra])
    node = None
    try:
        node = build_node(settings)
        # A stop signal, or a publish racing the context's shutdown, ends the run quietly
        # (counted in the summary); any other error stays loud.
        node.callback_guard.call(spin, node, duration_s=args.duration)
        return 0
    except (ContractError, ModelMismatchError) as error:
        print(f"ascento policy: {error}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            print("ascento_policy summary: " + json.dumps(node.summary()), file=sys.stderr,
                  flush=True)
            node.destroy_node()
        rclpy.try_shutdown()


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("policy", help="run the policy node (docs/policy.md)")
    build_parser(parser)
    parser.set_defaults(func=_from_ascento_cli)


def _from_ascento_cli(args) -> int:
    return run_args(args, [])
