"""The simulated robot node: :class:`~ascento_sim_bridge.sim_core.SimRobot` behind the real robot's
ROS interfaces (``docs/interfaces.md``). Thin: it converts messages and paces the loop.

One thread: the loop steps the physics and, while it waits (for a wall deadline in realtime, for
the period's command in lockstep), spins an EventsExecutor, so command callbacks and the reset
service never race the physics.

    python -m ascento_sim_bridge.node [--config FILE] [--set key=value ...] [--ros-args ...]
"""
from __future__ import annotations

import argparse
import array
import copy
import json
import os
import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from ascento_core.callback_guard import GuardedCallbacks, StopRequested, init_ros
from ascento_core.cdr import CdrTemplate, imu_template, joint_state_template
from ascento_core.config import ConfigError
from ascento_core.qos import rclpy_profile
from ascento_core.joint_command import CommandRejected
from ascento_core.realtime import cpu_latency_status, log_cpu_latency, request_cpu_latency
from ascento_sim_bridge.config import SimConfig, load_sim_config, parse_overrides
from ascento_sim_bridge.sim_core import SensorSample, SimRobot

# docs/interfaces.md "QoS profiles", from their one definition (ascento_core.qos)
SENSOR_QOS = rclpy_profile("sensor")
COMMAND_QOS = rclpy_profile("command")
LATCHED_QOS = rclpy_profile("latched")
CLOCK_QOS = rclpy_profile("clock")

REALTIME_REANCHOR_S = 0.25  # further behind than this: restart the deadlines (counted)


def stamp_msg(stamp_ns: int) -> Time:
    return Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)


def stamp_ns_of(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def check_templates_against_rclpy(imu_cdr: CdrTemplate, imu_msg: Imu, joint_cdr: CdrTemplate,
                                  joint_msg: JointState) -> None:
    """The CDR templates must produce exactly what rclpy serializes for the same values."""
    from rclpy.serialization import serialize_message

    rng = np.random.default_rng(11)
    imu = copy.deepcopy(imu_msg)
    imu.header.stamp = stamp_msg(1_234_567_890_123)
    imu_cdr.set_stamp_ns(1_234_567_890_123)
    for name, field in (("orientation_xyzw", imu.orientation),
                        ("angular_velocity", imu.angular_velocity),
                        ("linear_acceleration", imu.linear_acceleration)):
        axes = ("x", "y", "z", "w")[:4 if name == "orientation_xyzw" else 3]
        values = rng.normal(size=len(axes))
        for axis, value in zip(axes, values):
            setattr(field, axis, float(value))
        imu_cdr.set(name, values)
    joints = copy.deepcopy(joint_msg)
    joints.header.stamp = imu.header.stamp
    joint_cdr.set_stamp_ns(1_234_567_890_123)
    for name in ("position", "velocity", "effort"):
        values = rng.normal(size=len(joints.name))
        setattr(joints, name, values.tolist())
        joint_cdr.set(name, values)
    for what, template, msg in (("imu", imu_cdr, imu), ("joint_states", joint_cdr, joints)):
        expected = serialize_message(msg)
        if not template.same_message_as(expected):
            raise RuntimeError(f"the pre-serialized {what} template differs from rclpy's "
                               f"serialization ({len(template.to_bytes())} vs {len(expected)} "
                               f"bytes): this rmw is not the little-endian CDR assumed")


def _doubles(values: np.ndarray) -> array.array:
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


@dataclass
class LoopStats:
    """Loop figures for diagnostics and the benchmark."""

    periods: int = 0
    lockstep_timeouts: int = 0
    lockstep_resends: int = 0  # the period's last sample sent again while waiting (see config)
    stale_commands: int = 0  # lockstep: stamped before the period they arrived in
    unexpected_stamps: int = 0  # lockstep: stamped after the awaited period (a broken clock)
    realtime_reanchors: int = 0
    period_errors_s: list = field(default_factory=list)  # realtime pacing error per period

    def pacing_summary(self) -> dict:
        if not self.period_errors_s:
            return {}
        errors = np.asarray(self.period_errors_s) * 1e3
        return {"period_error_ms_mean": float(errors.mean()),
                "period_error_ms_p50": float(np.percentile(errors, 50)),
                "period_error_ms_p99": float(np.percentile(errors, 99)),
                "period_error_ms_max": float(errors.max())}


class SimNode(GuardedCallbacks, Node):
    def __init__(self, config: SimConfig, *, sim: SimRobot | None = None, frame_hook=None,
                 node_name: str = "ascento_sim"):
        super().__init__(node_name)
        self.config = config
        self.sim = sim or SimRobot(config)
        self.robot = self.sim.robot
        self.lockstep = config.clock_mode == "lockstep"
        self.stats = LoopStats()
        self.frame_hook = frame_hook  # called with the SimRobot after every period (rendering)
        self._joint_names = list(self.robot.joint_names)
        self._awaited_stamp_ns: int | None = None
        self._answered = False
        self._reset_requested = False
        self._last_reject_log_s = -1e9
        self._last_diagnostics_ns = -10**18
        self._terrain_episode = -1
        self._instabilities_logged = 0

        self.imu_pub = self.create_publisher(Imu, "imu", SENSOR_QOS)
        self.joint_state_pub = self.create_publisher(JointState, "joint_states", SENSOR_QOS)
        self.odom_pub = self.create_publisher(Odometry, "sim_ground_truth/odom", SENSOR_QOS)
        self.contacts_pub = self.create_publisher(Float64MultiArray, "sim_ground_truth/contacts",
                                                  SENSOR_QOS)
        self.terrain_pub = self.create_publisher(String, "sim_ground_truth/terrain", LATCHED_QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.clock_pub = (self.create_publisher(Clock, "/clock", CLOCK_QOS)
                          if self.lockstep else None)
        self.command_sub = self.create_subscription(JointState, "joint_commands",
                                                    self._on_command, COMMAND_QOS)
        self.create_service(Trigger, "sim/reset", self._on_reset)
        self._prepare_messages()
        self.cpu_latency = request_cpu_latency(config.cpu_latency_us)
        self.get_logger().info(
            f"simulated Ascento: {config.clock_mode}, terrain {config.terrain.kind}, seed "
            f"{config.seed}, sensors {config.sensor_rate_hz:g} Hz, control "
            f"{config.control_rate_hz:g} Hz, physics {self.robot.physics_timestep_s * 1e3:g} ms")
        log_cpu_latency(self.get_logger(), self.cpu_latency, "cpu_latency_us")

    def destroy_node(self):
        if self.cpu_latency is not None:
            self.cpu_latency.close()
        return super().destroy_node()

    # ---- messages -----------------------------------------------------------------------

    def _prepare_messages(self) -> None:
        imu_config = self.config.imu
        self._imu_msg = Imu()
        self._imu_msg.header.frame_id = imu_config.frame_id
        self._imu_msg.orientation_covariance = _diagonal(imu_config.orientation_covariance_diag)
        self._imu_msg.angular_velocity_covariance = _diagonal(
            imu_config.angular_velocity_covariance_diag)
        self._imu_msg.linear_acceleration_covariance = _diagonal(
            imu_config.linear_acceleration_covariance_diag)
        self._joint_msg = JointState()
        self._joint_msg.name = self._joint_names
        # The 250 Hz topics are written as pre-serialized CDR (ascento_core.cdr): the same bytes
        # as the messages above, checked here once, without a Python message per sample.
        self._imu_cdr = imu_template(imu_config.frame_id,
                                     self._imu_msg.orientation_covariance,
                                     self._imu_msg.angular_velocity_covariance,
                                     self._imu_msg.linear_acceleration_covariance)
        self._joint_cdr = joint_state_template(self._joint_names)
        check_templates_against_rclpy(self._imu_cdr, self._imu_msg, self._joint_cdr,
                                      self._joint_msg)
        self._clock_msg = Clock()
        self._odom_msg = Odometry()
        self._odom_msg.header.frame_id = "world"
        self._odom_msg.child_frame_id = "base_link"
        self._contacts_msg = Float64MultiArray()

    def _stamp_ns(self, sample_ns: int) -> int:
        """Stamp on the node clock: sim time in lockstep, the wall deadline in realtime."""
        return sample_ns if self.lockstep else self._wall_anchor_ns + (sample_ns - self._sim_anchor_ns)

    def publish_sample(self, sample: SensorSample, index_in_episode: int) -> None:
        self._last_sample = sample
        stamp_ns = self._stamp_ns(sample.stamp_ns)
        stamp = stamp_msg(stamp_ns)
        if self.clock_pub is not None and sample.period_start:
            self._clock_msg.clock = stamp
            self.clock_pub.publish(self._clock_msg)
        imu = self._imu_cdr
        imu.set_stamp_ns(stamp_ns)
        q = sample.orientation_wxyz
        imu.set("orientation_xyzw", (q[1], q[2], q[3], q[0]))
        imu.set("angular_velocity", sample.angular_velocity_rad_s)
        imu.set("linear_acceleration", sample.linear_acceleration_m_s2)
        self.imu_pub.publish(imu.to_bytes())
        joints = self._joint_cdr
        joints.set_stamp_ns(stamp_ns)
        joints.set("position", sample.joint_position_rad)
        joints.set("velocity", sample.joint_velocity_rad_s)
        joints.set("effort", sample.joint_effort_nm)
        self.joint_state_pub.publish(joints.to_bytes())
        if index_in_episode % self.sim.samples_per_ground_truth == 0:
            self._publish_ground_truth(stamp)
        if self.sim.episode != self._terrain_episode:
            self.terrain_pub.publish(String(data=self.sim.terrain_description()))
            self._terrain_episode = self.sim.episode

    def _publish_ground_truth(self, stamp: Time) -> None:
        # Evaluation-only topics: computing them (contact forces) for nobody is wasted time.
        if self.odom_pub.get_subscription_count() == 0 and \
                self.contacts_pub.get_subscription_count() == 0:
            return
        truth = self.sim.ground_truth()
        odom = self._odom_msg
        odom.header.stamp = stamp
        pose = odom.pose.pose
        p, q = truth.position_m, truth.orientation_wxyz
        pose.position.x, pose.position.y, pose.position.z = float(p[0]), float(p[1]), float(p[2])
        pose.orientation.w, pose.orientation.x = float(q[0]), float(q[1])
        pose.orientation.y, pose.orientation.z = float(q[2]), float(q[3])
        twist = odom.twist.twist
        v, w = truth.linear_velocity_m_s, truth.angular_velocity_rad_s
        twist.linear.x, twist.linear.y, twist.linear.z = float(v[0]), float(v[1]), float(v[2])
        twist.angular.x, twist.angular.y, twist.angular.z = float(w[0]), float(w[1]), float(w[2])
        self.odom_pub.publish(odom)
        self._contacts_msg.data = _doubles(truth.wheel_contact_force_n)
        self.contacts_pub.publish(self._contacts_msg)

    def publish_diagnostics(self, now_ns: int) -> None:
        status = self.sim.status()
        status.update({"lockstep_timeouts": self.stats.lockstep_timeouts,
                       "lockstep_resends": self.stats.lockstep_resends,
                       "stale_commands": self.stats.stale_commands,
                       "unexpected_stamps": self.stats.unexpected_stamps,
                       "realtime_reanchors": self.stats.realtime_reanchors,
                       "clock_mode": self.config.clock_mode,
                       "cpu_latency_request": cpu_latency_status(self.cpu_latency)})
        status.update(self.stats.pacing_summary())
        unstable = status["physics_instabilities"]
        if unstable > self._instabilities_logged:
            self._instabilities_logged = unstable
            self.get_logger().error(f"physics diverged {unstable} time(s) (MuJoCo reset the "
                                    f"state each time): this episode is not credible")
        summary = DiagnosticStatus(
            name="ascento_sim: motors", hardware_id="mujoco",
            level=DiagnosticStatus.ERROR if unstable else (
                DiagnosticStatus.WARN if status["in_damping"] else DiagnosticStatus.OK),
            message="physics diverged" if unstable else (
                "damping (no valid command within the timeout)" if status["in_damping"]
                else "following commands"),
            values=[KeyValue(key=k, value=str(v)) for k, v in status.items()])
        statuses = [summary]
        sample = getattr(self, "_last_sample", None)
        mode = "damping (timeout)" if status["in_damping"] else (
            "damping command" if self.sim.watchdog.active(self.sim.time_s) is not None
            and self.sim.watchdog.active(self.sim.time_s).is_damping else "pd")
        for index, joint in enumerate(self.robot.joints):
            values = {"mode": mode, "control": joint.control, "kp": joint.kp, "kd": joint.kd,
                      "torque_limit_nm": joint.torque_limit_nm}
            if sample is not None:
                values.update(position_rad=float(sample.joint_position_rad[index]),
                              velocity_rad_s=float(sample.joint_velocity_rad_s[index]),
                              effort_nm=float(sample.joint_effort_nm[index]))
            saturated = sample is not None and abs(values["effort_nm"]) >= joint.torque_limit_nm - 1e-9
            statuses.append(DiagnosticStatus(
                name=f"ascento_sim: motor {joint.name}", hardware_id="mujoco",
                level=DiagnosticStatus.WARN if saturated else DiagnosticStatus.OK,
                message="torque limit" if saturated else mode,
                values=[KeyValue(key=k, value=str(v)) for k, v in values.items()]))
        msg = DiagnosticArray(status=statuses)
        msg.header.stamp = stamp_msg(self._stamp_ns(now_ns))
        self.diagnostics_pub.publish(msg)

    # ---- commands and services ----------------------------------------------------------

    def _on_command(self, msg: JointState) -> None:
        if self.lockstep:
            stamp = stamp_ns_of(msg.header.stamp)
            if self._awaited_stamp_ns is None or stamp < self._awaited_stamp_ns:
                self.stats.stale_commands += 1
                return
            if stamp > self._awaited_stamp_ns:
                self.stats.unexpected_stamps += 1
                self._log_throttled(f"command stamped {stamp} ns, after the awaited period "
                                    f"{self._awaited_stamp_ns} ns: ignored")
                return
            self._answered = True  # a rejected answer is an answer too: the period steps on
        try:
            self.sim.submit(msg.name, msg.position, msg.velocity, msg.effort)
        except CommandRejected as error:
            self._log_throttled(f"joint command rejected ({error}); "
                                f"rejected so far: {self.sim.counters.rejected}")

    def _log_throttled(self, text: str) -> None:
        now = time.monotonic()
        if now - self._last_reject_log_s >= 1.0:
            self._last_reject_log_s = now
            self.get_logger().warning(text)

    def _on_reset(self, request, response):
        self._reset_requested = True
        response.success = True
        response.message = (f"episode {self.sim.episode + 1} starts at the next control period "
                            f"(sim time after {self.sim.time_s:.3f} s); motors in damping until "
                            f"the next command")
        return response

    # ---- loop ---------------------------------------------------------------------------

    def run(self, executor, *, duration_s: float | None = None) -> None:
        """Step until shutdown (or ``duration_s`` of sim time)."""
        sim = self.sim
        end_ns = None if duration_s is None else sim.time_ns + int(duration_s * 1e9)
        self._sim_anchor_ns = sim.time_ns
        self._wall_anchor_ns = time.time_ns()
        mono_anchor_ns = time.monotonic_ns()
        episode_index = 0
        if self.lockstep:
            self._await_controller(executor)
        self.publish_sample(sim.sample(), episode_index)
        while self._running() and (end_ns is None or sim.time_ns < end_ns):
            if self.lockstep:
                self._await_command(executor, sim.time_ns)
            else:
                self._spin_once(executor, 0.0)
            period_start_ns = sim.time_ns
            # Lockstep: the whole period first, then its samples back to back (a DDS write to a
            # reader that is awake costs a fraction of one that must wake it, measured).
            # Realtime: each sample at its deadline, so that a command received while waiting
            # acts from the next physics step on.
            pending = []
            for index in range(sim.samples_per_period):
                sim.advance_sensor_period()
                if index == sim.samples_per_period - 1 and self._reset_requested:
                    self._reset_requested = False
                    sim.reset()
                    self.get_logger().info(f"reset: episode {sim.episode}")
                pending.append(sim.sample())
                if not self.lockstep:
                    mono_anchor_ns = self._pace(executor, pending[-1], mono_anchor_ns)
                if not self.lockstep or index == sim.samples_per_period - 1:
                    for sample in pending:
                        episode_index = (0 if sample.stamp_ns == sim.episode_start_ns
                                         else episode_index + 1)
                        self.publish_sample(sample, episode_index)
                    pending.clear()
            self.stats.periods += 1
            if period_start_ns - self._last_diagnostics_ns >= self.config.diagnostics_period_s * 1e9:
                self._last_diagnostics_ns = period_start_ns
                self.publish_diagnostics(sim.time_ns)
            if self.frame_hook is not None:
                self.frame_hook(sim)

    def _pace(self, executor, sample: SensorSample, mono_anchor_ns: int) -> int:
        """Realtime: wait for the sample's wall deadline, measure the error; returns the anchor."""
        offset_ns = sample.stamp_ns - self._sim_anchor_ns
        deadline = mono_anchor_ns + offset_ns
        self._sleep_until(executor, deadline)
        error_s = (time.monotonic_ns() - deadline) * 1e-9
        if sample.period_start:
            self.stats.period_errors_s.append(error_s)
        if error_s > REALTIME_REANCHOR_S:
            self.stats.realtime_reanchors += 1
            self.get_logger().warning(f"realtime loop {error_s * 1e3:.0f} ms behind: deadlines "
                                      f"restart from now")
            mono_anchor_ns = time.monotonic_ns() - offset_ns
            self._wall_anchor_ns = time.time_ns() - offset_ns
        return mono_anchor_ns

    def _running(self) -> bool:
        return rclpy.ok(context=self.context) and not self.callback_guard.stop_requested

    def _spin_once(self, executor, timeout_s: float) -> None:
        self.callback_guard.call(executor.spin_once, timeout_sec=timeout_s)
        if self.callback_guard.stop_requested:
            # A callback (or spin_once) met the stop: unwind now, as the interrupt would have,
            # instead of finishing the period with publishes on a context that is going down.
            raise StopRequested

    def _await_controller(self, executor) -> None:
        """Lockstep starts once a controller is matched (joint_states subscribed, joint_commands
        published), or after the wait."""
        deadline = time.monotonic() + self.config.lockstep_start_wait_s
        while time.monotonic() < deadline and self._running():
            # joint_states carries the stamps a controller answers; imu is optional for it.
            if (self.joint_state_pub.get_subscription_count() > 0
                    and self.command_sub.get_publisher_count() > 0):
                return
            self._spin_once(executor, 0.01)
        self.get_logger().warning(f"lockstep: no controller matched within "
                                  f"{self.config.lockstep_start_wait_s} s; starting anyway")

    def _await_command(self, executor, stamp_ns: int) -> None:
        self._awaited_stamp_ns = stamp_ns
        self._answered = False
        now = time.monotonic()
        deadline = now + self.config.lockstep_wait_timeout_s
        resend_at = now + self.config.lockstep_resend_after_s
        while not self._answered and not self.callback_guard.stop_requested:
            now = time.monotonic()
            if now >= deadline:
                self.stats.lockstep_timeouts += 1
                break
            if now >= resend_at:
                # The same bytes again (the templates still hold the last sample): a controller
                # that has it already ignores the repeated stamp; one that lost it answers now.
                self.stats.lockstep_resends += 1
                self.imu_pub.publish(self._imu_cdr.to_bytes())
                self.joint_state_pub.publish(self._joint_cdr.to_bytes())
                resend_at = now + self.config.lockstep_resend_after_s
            self._spin_once(executor, max(0.0, min(deadline, resend_at) - now))
        # Commands that were queued behind the awaited one must not land in the next period.

    def _sleep_until(self, executor, deadline_ns: int) -> None:
        while not self.callback_guard.stop_requested:
            remaining = (deadline_ns - time.monotonic_ns()) * 1e-9
            if remaining <= 0:
                return
            self._spin_once(executor, remaining)


def _diagonal(values) -> array.array:
    matrix = np.zeros((3, 3))
    matrix[np.diag_indices(3)] = values
    return _doubles(matrix.ravel())


def build_arg_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog="ascento_sim_bridge.node", description="Simulated Ascento with the robot's ROS "
        "interfaces (docs/interfaces.md).")
    parser.add_argument("--config", default=None,
                        help="sim YAML (default: ascento_sim_bridge/config/sim.yaml)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override one config key, e.g. "
                        "clock_mode=lockstep, terrain.kind=flat, seed=3 (repeatable)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S seconds of sim time (default: run until stopped)")
    parser.add_argument("--render", default=None, metavar="FILE",
                        help="write frames of the tracking camera: .png (contact sheet), .gif, "
                        ".mp4 (H.264 via ffmpeg: PATH or the imageio-ffmpeg wheel); headless "
                        "(MUJOCO_GL=egl, else osmesa)")
    parser.add_argument("--render-fps", type=float, default=25.0, metavar="HZ",
                        help="frames per second of sim time for --render (default 25)")
    parser.add_argument("--viewer", action="store_true",
                        help="open MuJoCo's interactive viewer (needs a display)")
    parser.add_argument("--help-config", action="store_true",
                        help="list every config key with its help text and exit")
    return parser


def config_from_args(args) -> SimConfig:
    return load_sim_config(args.config, parse_overrides(args.overrides))


def print_config_help() -> None:
    from ascento_core.config import describe

    for key, kind, text in describe(SimConfig):
        print(f"{key:45s} {kind:10s} {text}")


def run_node(config: SimConfig, *, sim: SimRobot | None = None, duration_s: float | None = None,
             frame_hook=None, ros_args: list[str] | None = None, on_exit=None) -> int:
    init_ros(args=ros_args)
    node = None
    try:
        node = SimNode(config, sim=sim, frame_hook=frame_hook)
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
        executor.add_node(node)
        # A stop signal, or a publish racing the context's shutdown, ends the run quietly
        # (counted in the summary); any other error stays loud.
        node.callback_guard.call(node.run, executor, duration_s=duration_s)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            summary = {"periods": node.stats.periods, **node.sim.status(),
                       "lockstep_timeouts": node.stats.lockstep_timeouts,
                       "lockstep_resends": node.stats.lockstep_resends,
                       "stale_commands": node.stats.stale_commands,
                       **node.callback_guard.summary(),
                       "cpu_latency_request": cpu_latency_status(node.cpu_latency),
                       **node.stats.pacing_summary()}
            print("ascento_sim summary: " + json.dumps(summary), file=sys.stderr, flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
        if on_exit is not None:
            on_exit()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ros_args = rclpy.utilities.remove_ros_args(["prog", *argv])[1:]
    args = build_arg_parser().parse_args(ros_args)
    if args.help_config:
        print_config_help()
        return 0
    try:
        config = config_from_args(args)
    except ConfigError as error:
        print(f"ascento_sim: bad configuration: {error}", file=sys.stderr)
        return 2
    if args.render and not os.environ.get("MUJOCO_GL"):
        # MuJoCo reads MUJOCO_GL once, at its first import: choose, then start afresh with it.
        from ascento_sim_bridge.render import RenderError, check_output_path, probe_gl_backend

        try:
            check_output_path(args.render)
            backend = probe_gl_backend()
        except RenderError as error:
            print(f"ascento_sim: {error}", file=sys.stderr)
            return 2
        os.environ["MUJOCO_GL"] = backend
        os.execv(sys.executable, [sys.executable, "-m", "ascento_sim_bridge.node", *argv])
    try:
        sim = SimRobot(config)  # derived checks (rates, latency, terrain) fail before ROS starts
    except ConfigError as error:
        print(f"ascento_sim: bad configuration: {error}", file=sys.stderr)
        return 2
    hooks, finishers = [], []
    if args.render:
        from ascento_sim_bridge.render import FrameRecorder, RenderError

        try:
            recorder = FrameRecorder(sim.model, args.render, fps=args.render_fps)
        except RenderError as error:
            print(f"ascento_sim: {error}", file=sys.stderr)
            return 2
        hooks.append(recorder.capture)

        def write_frames():
            written = recorder.finish()
            print(f"ascento_sim: wrote {written} ({len(recorder.frames)} frames)"
                  if written else "ascento_sim: no frames rendered", file=sys.stderr, flush=True)
        finishers.append(write_frames)
    if args.viewer:
        if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
            print("ascento_sim: --viewer needs a display (DISPLAY is unset); use --render FILE",
                  file=sys.stderr)
            return 2
        import mujoco.viewer

        before = set(threading.enumerate())
        viewer = mujoco.viewer.launch_passive(sim.model, sim.data)
        viewer_threads = [t for t in threading.enumerate() if t not in before]
        hooks.append(lambda _sim: viewer.sync())

        def close_viewer():
            # close() only asks the viewer's thread to stop; exiting before that thread has
            # destroyed its window races GLFW's atexit terminate: a segfault (seen under Xvfb).
            viewer.close()
            for thread in viewer_threads:
                thread.join(timeout=5.0)
        finishers.append(close_viewer)

    def frame_hook(current):
        for hook in hooks:
            hook(current)

    def on_exit():
        for finish in finishers:
            finish()

    return run_node(config, sim=sim, duration_s=args.duration, ros_args=["prog", *argv],
                    frame_hook=frame_hook if hooks else None, on_exit=on_exit)


if __name__ == "__main__":
    sys.exit(main())
