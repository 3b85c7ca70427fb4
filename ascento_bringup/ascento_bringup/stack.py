"""The stack's process lists: who runs, in which start and stop order (pure; no rclpy).

Start order: recorder (hears everything from the first sample), motor side, policy, operator
side. Stop order (``stop_rank``, lowest first): policy, then the operator side and the recorder,
the motor side last, so that the motors are in damping (command timeout) before their driver
(or the sim) goes away. Every child gets the same ROS environment (domain, discovery range).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from ascento_bringup.supervisor import ChildSpec

RANK_POLICY = 10
RANK_OPERATOR = 20
RANK_RECORDER = 30
RANK_MOTOR_SIDE = 90


def _module(name: str) -> list[str]:
    return [sys.executable, "-m", name]


@dataclass
class PolicyOptions:
    model_path: Path
    sim_time: bool = False
    auto_start: bool = False
    shadow: bool = False
    overrides: list[str] = field(default_factory=list)


def policy_child(options: PolicyOptions, env: dict) -> ChildSpec:
    argv = _module("ascento_policy.node") + ["--model", str(Path(options.model_path).resolve())]
    if options.sim_time:
        argv.append("--sim-time")
    if options.auto_start:
        argv.append("--auto-start")
    if options.shadow:
        argv.append("--shadow")
    for assignment in options.overrides:
        argv += ["--set", assignment]
    return ChildSpec("policy", argv, essential=True, stop_rank=RANK_POLICY, env=env)


def teleop_child(device: str | None, env: dict) -> ChildSpec:
    argv = _module("ascento_teleop.node")
    if device:
        argv += ["--device", device]
    # Not essential: a lost teleop is the policy's teleop-loss path (hold, then controlled stop).
    return ChildSpec("teleop", argv, essential=False, stop_rank=RANK_OPERATOR, env=env)


def recorder_child(bag: str, sim_time: bool, env: dict) -> ChildSpec:
    argv = _module("ascento_record.recorder") + ["--output", bag]
    if sim_time:
        argv.append("--use-sim-time")
    return ChildSpec("record", argv, essential=False, stop_rank=RANK_RECORDER, env=env)


def sim_child(overrides: list[str], env: dict, extra_args: list[str] | None = None) -> ChildSpec:
    from ascento_sim_bridge.launch import sim_node_argv

    return ChildSpec("sim", sim_node_argv(overrides, extra_args=extra_args), essential=True,
                     stop_rank=RANK_MOTOR_SIDE, env=env)


def can_child(config: str | None, interface: str | None, env: dict) -> ChildSpec:
    argv = _module("ascento_can.node")
    if config:
        argv += ["--config", config]
    if interface:
        argv += ["--interface", interface]
    return ChildSpec("can", argv, essential=True, stop_rank=RANK_MOTOR_SIDE, env=env)


def sim_stack(*, policy: PolicyOptions, sim_overrides: list[str], teleop_device: str | None,
              teleop: bool, record_bag: str | None, env: dict,
              sim_extra_args: list[str] | None = None) -> list[ChildSpec]:
    children = []
    if record_bag:
        children.append(recorder_child(record_bag, policy.sim_time, env))
    children.append(sim_child(sim_overrides, env, sim_extra_args))
    children.append(policy_child(policy, env))
    if teleop:
        children.append(teleop_child(teleop_device, env))
    return children


def robot_stack(*, policy: PolicyOptions, can_config: str | None, can_interface: str | None,
                teleop_device: str | None, teleop: bool, record_bag: str | None, env: dict
                ) -> list[ChildSpec]:
    children = []
    if record_bag:
        children.append(recorder_child(record_bag, False, env))
    children.append(can_child(can_config, can_interface, env))
    children.append(policy_child(policy, env))
    if teleop:
        children.append(teleop_child(teleop_device, env))
    return children


def demo_sim_overrides(demo, *, seed: int) -> list[str]:
    """The sim of the full demo: lockstep, the single step, spawned in front of it."""
    return ["clock_mode=lockstep", f"seed={seed}", "terrain.kind=step",
            f"terrain.params.height_m={demo.step_height_m}",
            f"terrain.params.step_x_m={demo.step_x_m}", f"spawn.x_m={demo.spawn_x_m}"]


def demo_stack(*, demo, model_path: Path, bringup_config: str | None, bringup_overrides: list[str],
               policy_overrides: list[str], env: dict, sim_extra_args: list[str] | None = None
               ) -> list[ChildSpec]:
    operator = _module("ascento_bringup.demo_node")
    if bringup_config:
        operator += ["--config", bringup_config]
    for assignment in bringup_overrides:
        operator += ["--set", assignment]
    # No --auto-start: the operator resets the sim and calls policy/start once it has
    # discovered everything (demo_node.StartUp), so that no DDS delay eats into the sequence.
    return [
        sim_child(demo_sim_overrides(demo, seed=demo.seed), env, sim_extra_args),
        policy_child(PolicyOptions(model_path, sim_time=True, overrides=[
            f"safety.stand_up_time_s={demo.policy_stand_up_time_s}", *policy_overrides]), env),
        ChildSpec("demo", operator, essential=True, stop_rank=RANK_OPERATOR, env=env,
                  result_source=True),
    ]
