"""The policy node: messages <-> ``PolicyController``; topics and services of docs/interfaces.md.

Two clock modes, chosen by ``use_sim_time``:

- realtime: a dedicated thread ticks at absolute deadlines on CLOCK_MONOTONIC with the latest
  samples (``loop_timing.RealtimeLoop``); the executor thread only stores messages.
- lockstep (sim time): a tick runs in the sensor callback as soon as the IMU and joint sample of
  a control-period start are both in; the command is stamped with that sample's stamp, which is
  what the lockstep sim waits for.
"""
from __future__ import annotations

import array
import copy
import sys
import threading
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool, Float32MultiArray, MultiArrayDimension, String
from std_srvs.srv import Trigger

from ascento_core.callback_guard import GuardedCallbacks
from ascento_core.cdr import between_periods, joint_state_template
from ascento_core.qos import rclpy_profile
from ascento_core.realtime import cpu_latency_status, log_cpu_latency, request_cpu_latency
from ascento_policy.controller import CommandOut, PolicyController
from ascento_policy.loop_timing import DeadlineSchedule, LoopStats, RealtimeLoop
from ascento_policy.model import joint_state_problems
from ascento_policy.observation import (ImuSample, JointSample, TeleopCommand,
                                        heading_error_from_quat)
from ascento_policy.safety import State

# docs/interfaces.md "QoS profiles", from their one definition (ascento_core.qos)
SENSOR_QOS = rclpy_profile("sensor")
COMMAND_QOS = rclpy_profile("command")
LATCHED_QOS = rclpy_profile("latched")
# The loop thread must get the GIL back quickly from the executor thread (default 5 ms).
REALTIME_SWITCH_INTERVAL_S = 0.0002


def stamp_ns_of(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class PolicyNode(GuardedCallbacks, Node):
    def __init__(self, actor, robot, settings, *, node_name: str = "ascento_policy", **kwargs):
        super().__init__(node_name, **kwargs)
        self.actor, self.robot, self.settings = actor, robot, settings
        self.contract = actor.contract
        self.fingerprint = actor.fingerprint
        self.lockstep = bool(self.get_parameter("use_sim_time").value)
        self._sim_now_s: float | None = None
        self._first_sample_ns: int | None = None
        self.period_s = float(self.contract.control_period_s)
        self.period_ns = int(round(self.period_s * 1e9))
        self.controller = PolicyController(actor, robot, settings, start_s=self._now_s())
        self.stats = LoopStats()
        self.counters = {"joint_names_mismatch": 0, "clock_jumps_back": 0,
                         "velocity_missing": 0, "commands_published": 0}
        self._lock = threading.Lock()
        self._imu: ImuSample | None = None
        self._imu_stamp_ns = self._joints_stamp_ns = -1
        self._joints: JointSample | None = None
        self._joint_order: tuple[tuple[str, ...], np.ndarray] | None = None
        self._teleop = TeleopCommand()
        self._teleop_received_s: float | None = None
        self._auto_start_pending = settings.auto_start
        self._last_diagnostics_s = -1e18
        self._loop: RealtimeLoop | None = None
        self._contract_index = {name: i for i, name in enumerate(self.contract.joint_names)}
        self._robot_order = np.array([self._contract_index[n] for n in robot.joint_names])
        self._schedule = DeadlineSchedule(self.period_ns, 0)

        log = self.get_logger()
        self.command_pub = self.create_publisher(JointState, "joint_commands", COMMAND_QOS)
        self.shadow_pub = self.create_publisher(JointState, "policy/shadow_joint_commands",
                                                COMMAND_QOS)
        self.observation_pub = self.create_publisher(Float32MultiArray, "policy/observation",
                                                     SENSOR_QOS)
        self.action_pub = self.create_publisher(Float32MultiArray, "policy/action", SENSOR_QOS)
        self.state_pub = self.create_publisher(String, "policy/state", LATCHED_QOS)
        self.fingerprint_pub = self.create_publisher(String, "policy/contract_fingerprint",
                                                     LATCHED_QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        # Raw: in lockstep only period starts are ticked, so the samples in between (4 of 5 at
        # 250 Hz) are dropped on their stamp, before the 11-18 us of deserialization each.
        self.create_subscription(Imu, "imu", self._on_imu_raw, SENSOR_QOS, raw=True)
        self.create_subscription(JointState, "joint_states", self._on_joints_raw, SENSOR_QOS,
                                 raw=True)
        self.create_subscription(PoseStamped, "goal_pose", self._on_goal, COMMAND_QOS)
        self.create_subscription(Bool, "stair_mode", self._on_stair_mode, LATCHED_QOS)
        self.create_subscription(Bool, "estop", self._on_estop, LATCHED_QOS)
        self.create_service(Trigger, "policy/start", self._on_start)
        self.create_service(Trigger, "policy/stop", self._on_stop)
        self.create_service(Trigger, "policy/reset_estop", self._on_reset_estop)
        self._prepare_messages()
        self.cpu_latency = request_cpu_latency(settings.realtime_cpu_latency_us)
        log_cpu_latency(log, self.cpu_latency, "policy.realtime_cpu_latency_us")

        self.fingerprint_pub.publish(String(data=self.fingerprint))
        self._publish_transitions(self.controller.safety.transitions[-1:])
        self.controller.drain_transitions()
        log.info(f"policy contract {self.fingerprint}: {actor.network.kind} actor "
                 f"{actor.model_path}, metadata {actor.metadata_path}; observation "
                 f"{self.contract.observation_size} ({', '.join(t.name for t in self.contract.observation_terms)}), "
                 f"{self.contract.action_size} actions, period {self.period_s * 1e3:g} ms, "
                 f"velocities {self.controller.builder.joint_velocity_source}, mode "
                 f"{settings.mode}, clock {'lockstep (sim time)' if self.lockstep else 'realtime'}; "
                 f"warm-up {actor.warmup_ms:.1f} ms")

    def destroy_node(self):
        if self.cpu_latency is not None:
            self.cpu_latency.close()
        return super().destroy_node()

    # -- setup ----------------------------------------------------------------------------------
    def _prepare_messages(self) -> None:
        labels = MultiArrayDimension(label=self.fingerprint, size=self.contract.observation_size,
                                     stride=self.contract.observation_size)
        self._observation_msg = Float32MultiArray()
        self._observation_msg.layout.dim = [labels]
        self._action_msg = Float32MultiArray()
        self._action_msg.layout.dim = [MultiArrayDimension(
            label=self.fingerprint, size=self.contract.action_size, stride=self.contract.action_size)]
        self._command_msg = JointState()
        self._command_msg.name = list(self.robot.joint_names)
        self._empty_doubles = array.array("d")
        self._zero_velocities = array.array("d", bytes(8 * self.robot.num_joints))
        # Commands go out as pre-serialized CDR (ascento_core.cdr): a targets command (position
        # + velocity, no effort) and a damping command (empty position, zero velocity), each
        # checked once against rclpy's serialization of the message it stands for.
        names = list(self.robot.joint_names)
        self._targets_cdr = joint_state_template(names, effort=False)
        self._damping_cdr = joint_state_template(names, position=False, effort=False)
        self._check_command_templates()
        self._rehearsal_command = CommandOut(0.0, False, np.zeros(self.robot.num_joints),
                                             np.zeros(self.robot.num_joints))

    def make_realtime_loop(self) -> RealtimeLoop:
        self._loop = RealtimeLoop(self.period_s, self._realtime_tick, self.stats,
                                  priority=self.settings.realtime_thread_priority,
                                  log=self.get_logger().warning,
                                  guard_s=self.settings.realtime_guard_s,
                                  prepare=self.prewarm,
                                  prepare_lead_s=self.settings.realtime_prewarm_lead_s)
        return self._loop

    def run_realtime(self, executor, should_stop=None) -> None:
        """The realtime loop in this thread; callbacks run in the slack between ticks."""
        loop = self._loop or self.make_realtime_loop()
        guard = self.callback_guard
        loop.run(should_stop, idle=lambda timeout_s: guard.call(executor.spin_once,
                                                                 timeout_sec=timeout_s))

    def start_realtime_loop(self) -> None:
        """The realtime loop in a thread of its own (for callers that spin elsewhere)."""
        if self.lockstep:
            return
        sys.setswitchinterval(REALTIME_SWITCH_INTERVAL_S)
        self.make_realtime_loop().start()

    def stop_realtime_loop(self) -> None:
        if self._loop is not None:
            self._loop.stop()

    @property
    def schedule(self) -> DeadlineSchedule:
        return self._loop.schedule if self._loop is not None else self._schedule

    def _now_s(self) -> float:
        # In lockstep the node's time is the sim time of its last tick: requests and teleop then
        # land on the same timeline as the ticks, whatever order /clock arrives in.
        if self.lockstep and self._sim_now_s is not None:
            return self._sim_now_s
        return self.get_clock().now().nanoseconds * 1e-9

    # -- subscriptions --------------------------------------------------------------------------
    def _between_periods(self, raw: bytes) -> bool:
        return self.lockstep and between_periods(raw, self.period_ns)

    def _on_imu_raw(self, raw: bytes) -> None:
        if not self._between_periods(raw):
            self._on_imu(deserialize_message(raw, Imu))

    def _on_joints_raw(self, raw: bytes) -> None:
        if not self._between_periods(raw):
            self._on_joints(deserialize_message(raw, JointState))

    def _on_imu(self, msg: Imu) -> None:
        o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        has_orientation = msg.orientation_covariance[0] != -1.0
        stamp_ns = stamp_ns_of(msg.header.stamp)
        self._imu = ImuSample(stamp_ns * 1e-9,
                              np.array([o.w, o.x, o.y, o.z]) if has_orientation else None,
                              np.array([w.x, w.y, w.z]), np.array([a.x, a.y, a.z]))
        self._imu_stamp_ns = stamp_ns
        if self.lockstep:
            self._lockstep_maybe_tick()

    def _permutation(self, names) -> np.ndarray | None:
        key = tuple(names)
        if self._joint_order is not None and self._joint_order[0] == key:
            return self._joint_order[1]
        problems = joint_state_problems(self.contract, key)
        if problems:
            text = "; ".join(problems)
            if self.controller.safety.blocking_fault != text:
                self.counters["joint_names_mismatch"] += 1
                self.get_logger().error(f"refusing to run: {text}")
                with self._lock:
                    self.controller.safety.blocking_fault = text
            return None
        order = np.array([key.index(j) for j in self.contract.joint_names])
        self._joint_order = (key, order)
        with self._lock:
            self.controller.safety.blocking_fault = None
        return order

    def _on_joints(self, msg: JointState) -> None:
        order = self._permutation(msg.name)
        if order is None:
            return
        position = np.frombuffer(msg.position, dtype=np.float64) if len(msg.position) else None
        if position is None or position.size != len(order):
            self.counters["joint_names_mismatch"] += 1
            return
        if len(msg.velocity) == len(order):
            velocity = np.frombuffer(msg.velocity, dtype=np.float64)[order]
        else:
            velocity = np.full(len(order), np.nan)
            self.counters["velocity_missing"] += 1
        stamp_ns = stamp_ns_of(msg.header.stamp)
        self._joints = JointSample(stamp_ns * 1e-9, position[order], velocity)
        self._joints_stamp_ns = stamp_ns
        if self.lockstep:
            self._lockstep_maybe_tick()

    def _on_goal(self, msg: PoseStamped) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        self._teleop = TeleopCommand(np.array([p.x, p.y]),
                                     heading_error_from_quat([q.w, q.x, q.y, q.z]),
                                     float(p.z), self._teleop.stair_mode)
        self._teleop_received_s = self._now_s()

    def _on_stair_mode(self, msg: Bool) -> None:
        t = self._teleop
        self._teleop = TeleopCommand(t.goal_xy_m, t.heading_error_rad, t.height_command_m,
                                     bool(msg.data))

    def _on_estop(self, msg: Bool) -> None:
        with self._lock:
            self.controller.safety.set_estop(self._now_s(), bool(msg.data))
            transitions = self.controller.drain_transitions()
        if msg.data:
            self.get_logger().warning("e-stop: latched until policy/reset_estop")
        self._publish_transitions(transitions)

    # -- services -------------------------------------------------------------------------------
    def _service(self, response, request_fn, name):
        with self._lock:
            ok, message = request_fn(self._now_s())
            transitions = self.controller.drain_transitions()
        response.success, response.message = ok, message
        if not transitions:
            self.get_logger().info(f"{name}: {message}")
        self._publish_transitions(transitions)
        return response

    def request_start(self, reason: str = "policy/start") -> tuple[bool, str]:
        with self._lock:
            result = self.controller.safety.request_start(self._now_s(), reason)
            transitions = self.controller.drain_transitions()
        self._publish_transitions(transitions)
        return result

    def _on_start(self, request, response):
        return self._service(response, self.controller.safety.request_start, "policy/start")

    def _on_stop(self, request, response):
        return self._service(response, self.controller.safety.request_stop, "policy/stop")

    def _on_reset_estop(self, request, response):
        return self._service(response, self.controller.safety.reset_estop, "policy/reset_estop")

    # -- ticks ----------------------------------------------------------------------------------
    def _lockstep_maybe_tick(self) -> None:
        """Tick for a control-period start once its IMU and joint samples are both in.

        If one of the two streams has stopped (older than the staleness limit), the tick runs on
        the other one alone, so that the node answers with a damping command and the fault is
        reported instead of the lockstep sim waiting for nothing.
        """
        imu_ns, joints_ns = self._imu_stamp_ns, self._joints_stamp_ns
        stamp_ns = max(imu_ns, joints_ns)
        if stamp_ns < 0:
            return
        if self._first_sample_ns is None:
            self._first_sample_ns = stamp_ns
        if imu_ns != joints_ns:
            # The other stream's last sample (or, if it never came, the first sample of all).
            other_ns = min(imu_ns, joints_ns) if min(imu_ns, joints_ns) >= 0 else self._first_sample_ns
            if stamp_ns - other_ns <= self.controller.safety.stale_after_s * 1e9:
                return  # the other sample of this period is on its way
        schedule = self._schedule
        if stamp_ns + self.period_ns < schedule.next_deadline_ns:
            # Sim time went back (a new sim run): restart the schedule and the differences.
            self.counters["clock_jumps_back"] += 1
            self.get_logger().warning(f"sim clock jumped back to {stamp_ns * 1e-9:.3f} s")
            schedule.next_deadline_ns = stamp_ns
            self.controller.builder.reset()
        if schedule.serve_stamp(stamp_ns) is None:
            return
        self._sim_now_s = stamp_ns * 1e-9
        self._tick(self._sim_now_s, time.perf_counter(), stamp_s=self._sim_now_s)
        self._maybe_publish_diagnostics(self._sim_now_s)

    def prewarm(self) -> None:
        """Rehearse the next tick (observation, inference, command serialization) without
        publishing or changing any state; the realtime loop calls it just before a deadline."""
        with self._lock:
            self.controller.rehearse(self._imu, self._joints, self._teleop)
        self._command_bytes(self._rehearsal_command)

    def _realtime_tick(self, deadline_ns: int, woke_ns: int) -> None:
        self._tick(self._now_s(), time.perf_counter())
        self._maybe_publish_diagnostics(time.monotonic())

    def _tick(self, now_s: float, started: float, stamp_s: float | None = None) -> None:
        controller = self.controller
        with self._lock:
            safety = controller.safety
            if self._auto_start_pending and safety.state == State.DAMPING and \
                    safety.current_fault is None and not safety.estop_latched:
                self._auto_start_pending = False
                safety.request_start(now_s, "auto_start")
            result = controller.tick(now_s, self._imu, self._joints, self._teleop,
                                     self._teleop_received_s, stamp_s=stamp_s)
        publishing = time.perf_counter()
        # The command first: the motors wait for it, the debug topics do not.
        if result.command is not None:
            self._publish_command(self.command_pub, result.command)
            self.counters["commands_published"] += 1
        if result.shadow_command is not None:
            self._publish_command(self.shadow_pub, result.shadow_command)
        commanded = time.perf_counter()
        # The debug topics only while someone listens (a late subscriber of a volatile topic
        # sees the same stream either way): unread, their two publishes were a third of a tick.
        if result.observation is not None and self.observation_pub.get_subscription_count():
            self._observation_msg.data = array.array("f", result.observation.tobytes())
            self.observation_pub.publish(self._observation_msg)
        if result.raw_action is not None and self.action_pub.get_subscription_count():
            self._action_msg.data = array.array("f", result.raw_action.astype(np.float32).tobytes())
            self.action_pub.publish(self._action_msg)
        done = time.perf_counter()
        stats = self.stats
        stats.compute_s.add(done - started)
        stats.publish_s.add(done - publishing)
        stats.observation_s.add(result.observation_s)
        if result.raw_action is not None:
            stats.inference_s.add(result.inference_s)
        stats.tick_started(started)
        if result.command is not None or result.shadow_command is not None:
            if self.lockstep:  # sim time does not pass during a tick: tick start to publish
                stats.sensor_to_command_s.add(commanded - started)
            else:
                stats.sensor_to_command_s.add(time.time() - (done - commanded) - result.stamp_s)
        if result.transitions:
            self._publish_transitions(result.transitions)

    def _command_message(self, command: CommandOut) -> JointState:
        """The message a command stands for: the fields of
        ascento_core.joint_command.to_message_fields (empty position = damping, empty effort =
        no feed-forward), in the robot's joint order."""
        msg = copy.deepcopy(self._command_msg)
        stamp_ns = int(round(command.stamp_s * 1e9))
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        if command.damping:
            msg.position, msg.velocity = self._empty_doubles, self._zero_velocities
        else:
            order = self._robot_order
            msg.position = command.position_rad[order].astype(np.float64).tolist()
            msg.velocity = command.velocity_rad_s[order].astype(np.float64).tolist()
        msg.effort = self._empty_doubles
        return msg

    def _command_bytes(self, command: CommandOut) -> bytes:
        stamp_ns = int(round(command.stamp_s * 1e9))
        if command.damping:
            template = self._damping_cdr
            template.set_stamp_ns(stamp_ns)
            return template.to_bytes()  # velocity stays the template's zeros
        order = self._robot_order
        template = self._targets_cdr
        template.set_stamp_ns(stamp_ns)
        template.set("position", command.position_rad[order])
        template.set("velocity", command.velocity_rad_s[order])
        return template.to_bytes()

    def _check_command_templates(self) -> None:
        rng = np.random.default_rng(5)
        n = self.robot.num_joints
        for command, template in (
                (CommandOut(12.345678901, False, rng.normal(size=n), rng.normal(size=n)),
                 self._targets_cdr), (CommandOut(0.02, True), self._damping_cdr)):
            self._command_bytes(command)
            if not template.same_message_as(serialize_message(self._command_message(command))):
                raise RuntimeError("the pre-serialized joint command differs from rclpy's "
                                   "serialization: this rmw is not the little-endian CDR assumed")

    def _publish_command(self, publisher, command: CommandOut) -> None:
        publisher.publish(self._command_bytes(command))

    def _publish_transitions(self, transitions) -> None:
        for transition in transitions:
            text = transition.text
            if transition.state == State.DAMPING and transition.reason != "startup":
                self.get_logger().warning(f"state {transition.previous.value} -> {text}")
            else:
                self.get_logger().info(f"state {transition.previous.value} -> {text}")
            self.state_pub.publish(String(data=text))

    # -- diagnostics ----------------------------------------------------------------------------
    DIAGNOSTICS_WINDOW = 500  # ticks (10 s at 50 Hz) behind the /diagnostics percentiles

    def summary(self, window: int | None = None) -> dict:
        """Every figure and counter of the loop (diagnostics, benchmark, logs); percentiles over
        the latest ``window`` ticks, or over every stored one."""
        c = self.controller
        s = self.stats
        schedule = self.schedule
        ms = 1e3

        def pct(stats, q):
            return stats.percentile(q, window) * ms

        return {
            "fingerprint": self.fingerprint,
            "state": c.safety.state.value,
            "current_fault": c.safety.current_fault or "",
            "teleop_phase": c.safety.teleop_phase.value,
            "clock": "lockstep" if self.lockstep else "realtime",
            "cpu_latency_request": cpu_latency_status(self.cpu_latency),
            "ticks": schedule.ticks,
            "missed_ticks": schedule.missed_ticks,
            "overruns": schedule.overruns,
            "loop_rate_hz": s.loop_rate_hz(),
            "period_error_ms_p50": pct(s.period_error_s, 50),
            "period_error_ms_p99": pct(s.period_error_s, 99),
            "period_error_ms_max": s.period_error_s.max * ms,
            "compute_ms_p50": pct(s.compute_s, 50),
            "compute_ms_p99": pct(s.compute_s, 99),
            "compute_ms_max": s.compute_s.max * ms,
            "bare_inference_ms_p50": pct(s.inference_s, 50),
            "bare_inference_ms_p99": pct(s.inference_s, 99),
            "observation_ms_p50": pct(s.observation_s, 50),
            "observation_ms_p99": pct(s.observation_s, 99),
            "publish_ms_p50": pct(s.publish_s, 50),
            "publish_ms_p99": pct(s.publish_s, 99),
            "sensor_to_command_ms_p50": pct(s.sensor_to_command_s, 50),
            "sensor_to_command_ms_p99": pct(s.sensor_to_command_s, 99),
            "gc_in_slack_ms_max": s.gc_s.max * ms,
            **{f"fault_{k}": v for k, v in c.safety.counters.faults.items()},
            "transitions": c.safety.counters.transitions,
            "action_clipped": c.decoder.counters.action_clipped,
            "clamped_position": c.decoder.counters.clamped_position,
            "clamped_velocity": c.decoder.counters.clamped_velocity,
            "height_command_clamped": c.builder.counters.height_command_clamped,
            "goal_direction_clipped": c.builder.counters.goal_direction_clipped,
            "orientation_fallback_used": c.builder.counters.orientation_fallback_used,
            "velocity_first_sample": c.builder.counters.velocity_first_sample,
            "heading_hold_latched": c.heading_hold.counters.latched,
            "heading_hold_no_yaw": c.heading_hold.counters.no_yaw,
            **self.counters,
            # How the process was stopped (ascento_core.callback_guard), not faults.
            **self.callback_guard.summary(),
        }

    def _maybe_publish_diagnostics(self, now_s: float) -> None:
        if now_s - self._last_diagnostics_s < self.settings.diagnostics_period_s:
            return
        self._last_diagnostics_s = now_s
        self.publish_diagnostics()

    def publish_diagnostics(self) -> None:
        summary = self.summary(window=self.DIAGNOSTICS_WINDOW)
        status = DiagnosticStatus()
        status.name = f"{self.get_name()}: policy loop"
        status.hardware_id = self.fingerprint
        state = summary["state"]
        bad = summary["missed_ticks"] > 0 or summary["overruns"] > 0
        status.level = DiagnosticStatus.WARN if (state == "DAMPING" or bad) else DiagnosticStatus.OK
        status.message = f"{state}" + (f" ({summary['current_fault']})" if summary["current_fault"]
                                       else "")
        status.values = [KeyValue(key=k, value=(f"{v:.4f}" if isinstance(v, float) else str(v)))
                         for k, v in summary.items()]
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [status]
        self.diagnostics_pub.publish(msg)


def build_node(settings, *, model_path=None, metadata_path=None, robot=None, ros_args=None,
               **node_kwargs) -> PolicyNode:
    """Load the actor (all startup checks) and create the node; rclpy must be initialized."""
    from ascento_core.robot import load_robot
    from ascento_policy.model import load_actor

    robot = robot or load_robot()
    actor = load_actor(model_path or resolve_model_path(settings.model_path), robot,
                       metadata_path or (settings.metadata_path or None),
                       warmup_inferences=settings.warmup_inferences)
    return PolicyNode(actor, robot, settings, **node_kwargs)


def resolve_model_path(path: str):
    from pathlib import Path

    from ascento_core.contract import ContractError
    from ascento_core.paths import models_dir

    if not path:
        raise ContractError("policy.model_path: no actor configured; set it in policy.yaml or "
                            "pass --model")
    candidate = Path(path)
    return candidate if candidate.is_absolute() else models_dir() / candidate


def spin(node: PolicyNode, *, duration_s: float | None = None) -> None:
    """Lockstep: spin (ticks run in the sensor callbacks). Realtime: the deadline loop in this
    thread, spinning the executor between ticks."""
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    end = None if duration_s is None else time.monotonic() + duration_s
    expired = (lambda: False) if end is None else (lambda: time.monotonic() >= end)
    guard = node.callback_guard
    try:
        if node.lockstep:
            while rclpy.ok(context=node.context) and not guard.stop_requested and not expired():
                guard.call(executor.spin_once, timeout_sec=0.1)
        else:
            node.run_realtime(executor, lambda: (expired() or guard.stop_requested
                                                 or not rclpy.ok(context=node.context)))
    finally:
        node.stop_realtime_loop()
        executor.remove_node(node)


def main(argv=None) -> int:
    from ascento_policy.cli import run_cli

    return run_cli(sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())

