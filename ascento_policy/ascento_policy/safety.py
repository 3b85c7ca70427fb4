"""The policy node's safety state machine. Pure: the clock is passed in, nothing is read here.

    DAMPING --policy/start--> STAND_UP --stand_up_time_s--> RUNNING
    DAMPING --policy/start (shadow mode)--> SHADOW
    any state --e-stop | stale IMU/joints | NaN/Inf | fall | inference error | policy/stop
              | teleop lost + controlled stop done | spinning (yaw rate watchdog)--> DAMPING

The e-stop is latched: after it, policy/start is refused until policy/reset_estop, which itself
is refused while the e-stop input still says stop. Every transition carries a reason and is kept
in ``transitions`` for the node to log and publish ("STATE: reason").

Teleop loss (no goal_pose) never jumps to DAMPING at once, because a wheeled biped in damping
falls over: after ``teleop_hold_after_s`` the goal becomes "hold position"; after
``teleop_stop_after_s`` the height command is lowered to the contract's minimum over
``controlled_stop_time_s`` (crouch in place), and only then DAMPING.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass, field


class State(str, enum.Enum):
    DAMPING = "DAMPING"
    STAND_UP = "STAND_UP"
    RUNNING = "RUNNING"
    SHADOW = "SHADOW"


class TeleopPhase(str, enum.Enum):
    ACTIVE = "active"
    HOLD = "hold_position"
    STOPPING = "controlled_stop"


@dataclass(frozen=True)
class Transition:
    time_s: float
    previous: State
    state: State
    reason: str

    @property
    def text(self) -> str:
        return f"{self.state.value}: {self.reason}"


@dataclass
class SensorHealth:
    """What one tick knows about its inputs (stamps on the node clock, s)."""

    imu_stamp_s: float | None
    joints_stamp_s: float | None
    input_fault: str | None = None  # NaN/Inf or unusable input, described
    tilt_rad: float | None = None
    yaw_rate_rad_s: float | None = None  # angular velocity about up (IMU), rad/s


FAULT_KINDS = ("estop", "stale_imu", "stale_joints", "non_finite_input", "non_finite_output",
               "fall", "inference_error", "teleop_lost", "start_refused", "joint_names_mismatch",
               "spin")


@dataclass
class SafetyCounters:
    faults: dict = field(default_factory=lambda: {k: 0 for k in FAULT_KINDS})
    transitions: int = 0


class SafetySupervisor:
    def __init__(self, settings, period_s: float, *, shadow: bool = False, start_s: float = 0.0):
        self.settings = settings
        self.period_s = float(period_s)
        self.shadow = shadow
        self.state = State.DAMPING
        self.entered_s = start_s
        self.estop_latched = False
        self.estop_input = False
        self.transitions: list[Transition] = [
            Transition(start_s, State.DAMPING, State.DAMPING, "startup")]
        self.counters = SafetyCounters()
        self.current_fault: str | None = "no sensor data yet"
        self.teleop_phase = TeleopPhase.ACTIVE
        # A fault no tick can clear (joint_states names differ from the contract): DAMPING for good.
        self.blocking_fault: str | None = None
        self.spinning_since_s: float | None = None

    # -- helpers --------------------------------------------------------------------------------
    @property
    def policy_active(self) -> bool:
        return self.state in (State.RUNNING, State.SHADOW)

    @property
    def stale_after_s(self) -> float:
        return self.settings.stale_after_periods * self.period_s

    def _go(self, now_s: float, state: State, reason: str) -> Transition:
        transition = Transition(now_s, self.state, state, reason)
        self.state, self.entered_s = state, now_s
        self.transitions.append(transition)
        self.counters.transitions += 1
        if state != State.RUNNING and state != State.SHADOW:
            self.teleop_phase = TeleopPhase.ACTIVE
        return transition

    def _fault(self, now_s: float, kind: str, reason: str) -> Transition | None:
        self.counters.faults[kind] += 1
        if self.state == State.DAMPING:
            return None
        return self._go(now_s, State.DAMPING, reason)

    def sensor_fault(self, now_s: float, health: SensorHealth) -> tuple[str, str] | None:
        """(kind, reason) of the first fault in ``health``, or None."""
        if self.blocking_fault:
            return "joint_names_mismatch", self.blocking_fault
        limit = self.stale_after_s
        for kind, name, stamp in (("stale_imu", "IMU", health.imu_stamp_s),
                                  ("stale_joints", "joint_states", health.joints_stamp_s)):
            if stamp is None:
                return kind, f"no {name} sample received"
            age = now_s - stamp
            if age > limit + 1e-9:
                return kind, (f"{name} is {age * 1e3:.1f} ms old (limit "
                              f"{self.settings.stale_after_periods:g} periods = {limit * 1e3:.1f} ms)")
        if health.input_fault:
            return "non_finite_input", health.input_fault
        if health.tilt_rad is not None and health.tilt_rad > self.settings.tilt_limit_rad:
            return "fall", (f"tilt {health.tilt_rad:.3f} rad beyond the limit "
                            f"{self.settings.tilt_limit_rad:.3f} rad (fall)")
        return None

    # -- requests -------------------------------------------------------------------------------
    def request_start(self, now_s: float, reason: str = "policy/start") -> tuple[bool, str]:
        if self.estop_latched:
            self.counters.faults["start_refused"] += 1
            return False, "refused: e-stop latched (call policy/reset_estop once it is released)"
        if self.state != State.DAMPING:
            return False, f"refused: already {self.state.value}"
        fault = self.blocking_fault or self.current_fault
        if fault:
            self.counters.faults["start_refused"] += 1
            return False, f"refused: {fault}"
        target = State.SHADOW if self.shadow else State.STAND_UP
        self._go(now_s, target, reason)
        return True, f"{target.value}: {reason}"

    def request_stop(self, now_s: float, reason: str = "policy/stop") -> tuple[bool, str]:
        if self.state == State.DAMPING:
            return True, "already DAMPING"
        self._go(now_s, State.DAMPING, reason)
        return True, f"DAMPING: {reason}"

    def set_estop(self, now_s: float, active: bool) -> Transition | None:
        self.estop_input = bool(active)
        if not active:
            return None
        newly = not self.estop_latched
        self.estop_latched = True
        if self.state != State.DAMPING:
            return self._fault(now_s, "estop", "e-stop")
        if newly:
            self.counters.faults["estop"] += 1
        return None

    def reset_estop(self, now_s: float) -> tuple[bool, str]:
        if self.estop_input:
            return False, "refused: the e-stop input still says stop"
        if not self.estop_latched:
            return True, "no e-stop latched"
        self.estop_latched = False
        return True, "e-stop reset; state stays DAMPING until policy/start"

    # -- per tick -------------------------------------------------------------------------------
    def check_inputs(self, now_s: float, health: SensorHealth) -> Transition | None:
        """Before inference: staleness, NaN/Inf inputs, fall. Also ends the stand-up."""
        fault = self.sensor_fault(now_s, health)
        self.current_fault = fault[1] if fault else None
        if fault is not None:
            if self.state == State.DAMPING:
                return None
            return self._fault(now_s, *fault)
        spin = self._spin_watchdog(now_s, health.yaw_rate_rad_s)
        if spin is not None:
            return spin
        if self.state == State.STAND_UP and \
                now_s - self.entered_s >= self.settings.stand_up_time_s - 1e-9:
            return self._go(now_s, State.RUNNING,
                            f"stand-up complete after {now_s - self.entered_s:.2f} s")
        return None

    def _spin_watchdog(self, now_s: float, yaw_rate_rad_s: float | None) -> Transition | None:
        """A policy that turns faster than the limit for longer than allowed is stopped: a
        spinning wheeled biped is a hazard to the people and cables around it."""
        limit = self.settings.max_yaw_rate_rad_s
        if limit <= 0.0 or self.state != State.RUNNING or yaw_rate_rad_s is None \
                or abs(yaw_rate_rad_s) <= limit:
            self.spinning_since_s = None
            return None
        if self.spinning_since_s is None:
            self.spinning_since_s = now_s
        duration = now_s - self.spinning_since_s
        if duration < self.settings.max_yaw_rate_time_s - 1e-9:
            return None
        self.spinning_since_s = None
        return self._fault(now_s, "spin", (
            f"yaw rate {yaw_rate_rad_s:+.1f} rad/s beyond the limit {limit:g} rad/s for "
            f"{duration:.2f} s (spinning)"))

    def inference_failed(self, now_s: float, reason: str) -> Transition | None:
        self.current_fault = reason
        return self._fault(now_s, "inference_error", reason)

    def output_not_finite(self, now_s: float, reason: str) -> Transition | None:
        self.current_fault = reason
        return self._fault(now_s, "non_finite_output", reason)

    def stand_up_fraction(self, now_s: float) -> float:
        if self.state != State.STAND_UP:
            return 1.0
        return min(1.0, max(0.0, (now_s - self.entered_s) / self.settings.stand_up_time_s))

    def teleop(self, now_s: float, last_teleop_s: float | None) -> tuple[TeleopPhase, float]:
        """Teleop phase and the controlled stop's progress (0..1); may end in DAMPING.

        The age counts from the later of the last goal_pose and the policy's start, so that a
        start without teleop holds position and then stops, like a lost link.
        """
        if not self.policy_active:
            return TeleopPhase.ACTIVE, 0.0
        reference = self.entered_s if last_teleop_s is None else max(last_teleop_s, self.entered_s)
        age = now_s - reference
        s = self.settings
        if age < s.teleop_hold_after_s:
            self.teleop_phase = TeleopPhase.ACTIVE
            return self.teleop_phase, 0.0
        if age < s.teleop_stop_after_s:
            self.teleop_phase = TeleopPhase.HOLD
            return self.teleop_phase, 0.0
        progress = 1.0 if s.controlled_stop_time_s <= 0 else \
            (age - s.teleop_stop_after_s) / s.controlled_stop_time_s
        if progress >= 1.0:
            self._fault(now_s, "teleop_lost",
                        f"teleop lost for {age:.2f} s: controlled stop completed")
            return TeleopPhase.ACTIVE, 0.0
        self.teleop_phase = TeleopPhase.STOPPING
        return self.teleop_phase, max(0.0, progress)
