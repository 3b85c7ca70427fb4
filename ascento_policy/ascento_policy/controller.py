"""One control tick, message-free: inputs -> observation -> inference -> safety -> command.

The node calls ``PolicyController.tick`` once per control period with the latest samples (the
samples of that period in lockstep) and publishes what comes back. Everything that decides what
the motors get is here, so that every transition and refusal is tested without ROS.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ascento_policy.actions import ActionDecoder
from ascento_policy.heading_hold import HeadingHold
from ascento_policy.observation import (ImuSample, JointSample, ObservationBuilder,
                                        ObservationError, TeleopCommand, tilt_rad,
                                        yaw_rate_rad_s, yaw_single)
from ascento_policy.safety import SafetySupervisor, SensorHealth, State, TeleopPhase, Transition


@dataclass
class CommandOut:
    """A joint command in contract joint order; ``damping`` = empty position (kp dropped)."""

    stamp_s: float
    damping: bool
    position_rad: np.ndarray | None = None
    velocity_rad_s: np.ndarray | None = None


@dataclass
class TickResult:
    stamp_s: float
    state: State
    observation: np.ndarray | None
    raw_action: np.ndarray | None
    command: CommandOut | None  # for joint_commands; never set in shadow mode
    shadow_command: CommandOut | None  # what SHADOW would command
    transitions: list[Transition] = field(default_factory=list)
    teleop_phase: TeleopPhase = TeleopPhase.ACTIVE
    inference_s: float = 0.0
    observation_s: float = 0.0


class PolicyController:
    def __init__(self, actor, robot, settings, *, start_s: float = 0.0):
        self.actor = actor
        self.contract = actor.contract
        self.network = actor.network
        self.period_s = float(self.contract.control_period_s)
        self.shadow = settings.mode == "shadow"
        self.builder = ObservationBuilder(
            self.contract, default_height_m=robot.default_base_height_m,
            imu_mounting_wxyz=settings.imu.mounting_rotation_wxyz,
            orientation_fallback=settings.imu.orientation_fallback,
            joint_velocity_source=settings.joint_velocity_source)
        self.decoder = ActionDecoder(self.contract, robot)
        self.heading_hold = HeadingHold(settings.heading_hold)
        self.safety = SafetySupervisor(settings.safety, self.period_s, shadow=self.shadow,
                                       start_s=start_s)
        self.last_action = np.zeros(self.contract.action_size)
        self._reported = len(self.safety.transitions)

    def _new_transitions(self) -> list[Transition]:
        fresh = self.safety.transitions[self._reported:]
        self._reported = len(self.safety.transitions)
        return fresh

    def drain_transitions(self) -> list[Transition]:
        """Transitions from requests (start/stop/e-stop) not yet returned by a tick."""
        return self._new_transitions()

    def effective_teleop(self, teleop: TeleopCommand, phase: TeleopPhase,
                         stop_progress: float) -> TeleopCommand:
        if phase == TeleopPhase.ACTIVE:
            return teleop
        height = self.builder.default_height_m if teleop.height_command_m is None \
            else float(np.clip(teleop.height_command_m, *self.builder.height_range_m))
        if phase == TeleopPhase.STOPPING:
            lowest = self.builder.height_range_m[0]
            height = height + stop_progress * (lowest - height)
        return TeleopCommand(goal_xy_m=np.zeros(2), heading_error_rad=0.0,
                             height_command_m=height, stair_mode=teleop.stair_mode)

    def rehearse(self, imu: ImuSample | None, joints: JointSample | None,
                 teleop: TeleopCommand) -> None:
        """The observation and inference of a tick on these samples, with no effect on any
        state or counter: run shortly before a deadline, the tick itself then finds its code and
        the network's weights in the CPU caches (a shared core evicts them during the sleep)."""
        if imu is None or joints is None:
            return
        observation = self.builder.rehearse(imu, joints, teleop, self.last_action, self.period_s)
        if observation is None:
            return
        try:
            raw_action = np.asarray(self.network(observation), dtype=np.float64)
        except Exception:  # noqa: BLE001 - the tick itself reports inference errors
            return
        if raw_action.shape != (self.contract.action_size,):
            return
        counters = self.decoder.counters
        saved = (counters.action_clipped, counters.clamped_position, counters.clamped_velocity,
                 dict(counters.per_joint))
        try:
            self.decoder.decode(self.decoder.clip(raw_action))
        finally:
            (counters.action_clipped, counters.clamped_position, counters.clamped_velocity,
             counters.per_joint) = saved

    def tick(self, now_s: float, imu: ImuSample | None, joints: JointSample | None,
             teleop: TeleopCommand, teleop_received_s: float | None,
             stamp_s: float | None = None) -> TickResult:
        """``stamp_s``: the stamp for the command (default: the joint sample's)."""
        safety = self.safety
        phase, stop_progress = safety.teleop(now_s, teleop_received_s)
        if stamp_s is None:
            stamp_s = joints.stamp_s if joints is not None else now_s
        observation, input_fault, tilt, yaw_rate = None, None, None, None
        if imu is not None and joints is not None:
            # The observation of an inactive policy is the one of a fresh episode (no last action).
            last_action = self.last_action if safety.policy_active else \
                np.zeros(self.contract.action_size)
            built = time.perf_counter()
            try:
                command_in = self.effective_teleop(teleop, phase, stop_progress)
                # The heading hold reads the base orientation only at rest; ``build`` then
                # reuses it rather than computing it a second time this tick.
                orientation = None
                if safety.policy_active:
                    def base_yaw_rad() -> float | None:
                        nonlocal orientation
                        if imu.orientation_wxyz is None:
                            return None  # the accelerometer fallback knows no yaw
                        orientation = self.builder.base_orientation(imu)
                        return yaw_single(orientation[0])
                    command_in = self.heading_hold.resolve(command_in, base_yaw_rad)
                else:
                    self.heading_hold.release()
                observation = self.builder.build(imu, joints, command_in, last_action,
                                                 self.period_s, orientation)
                tilt = tilt_rad(self.builder.last_projected_gravity)
                # Both in the base frame (the IMU's mount rotation applied).
                yaw_rate = yaw_rate_rad_s(self.builder.last_projected_gravity,
                                          self.builder.base_angular_velocity(imu))
            except ObservationError as error:
                input_fault = str(error)
            observation_s = time.perf_counter() - built
        else:
            observation_s = 0.0
        health = SensorHealth(imu.stamp_s if imu is not None else None,
                              joints.stamp_s if joints is not None else None, input_fault, tilt,
                              yaw_rate)
        was_active = safety.policy_active
        safety.check_inputs(now_s, health)

        raw_action, inference_s = None, 0.0
        if observation is not None and safety.current_fault is None:
            start = time.perf_counter()
            try:
                raw_action = np.asarray(self.network(observation), dtype=np.float64)
            except Exception as error:  # any failure of the network is a fault, never a crash
                safety.inference_failed(now_s, f"inference error: {type(error).__name__}: {error}")
            inference_s = time.perf_counter() - start
            if raw_action is not None:
                if raw_action.shape != (self.contract.action_size,):
                    safety.inference_failed(now_s, f"inference returned shape {raw_action.shape}, "
                                            f"expected ({self.contract.action_size},)")
                    raw_action = None
                elif not np.isfinite(raw_action).all():
                    safety.output_not_finite(now_s, f"action is not finite: {raw_action.tolist()}")

        state = safety.state
        if state == State.RUNNING and not was_active:
            self.last_action = np.zeros(self.contract.action_size)
        command, shadow_command = None, None
        if state in (State.RUNNING, State.SHADOW) and raw_action is not None:
            clipped = self.decoder.clip(raw_action)
            self.last_action = clipped
            targets = self.decoder.decode(clipped)
            out = CommandOut(stamp_s, False, targets.position_rad, targets.velocity_rad_s)
            if state == State.RUNNING:
                command = out
            else:
                shadow_command = out
        elif state == State.STAND_UP:
            targets = self.decoder.default_targets(joints.position_rad,
                                                   safety.stand_up_fraction(now_s))
            command = CommandOut(stamp_s, False, targets.position_rad, targets.velocity_rad_s)
        else:
            command = CommandOut(stamp_s, True)
        if not safety.policy_active:
            self.last_action = np.zeros(self.contract.action_size)
        if self.shadow:
            command = None  # shadow mode never commands, not even damping
        return TickResult(stamp_s, state, observation, raw_action, command, shadow_command,
                          self._new_transitions(), phase, inference_s, observation_s)
