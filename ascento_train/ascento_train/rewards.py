"""Reward terms, pure and batched (numpy, (N,) outputs), each per step, already times ``dt``.

Paper (Table "Rewards") terms 1-4, then shaping terms (legged_gym style); coefficients come from
``RewardConfig`` and are documented in docs/training.md. Distances are in the xy plane: the
goal is a ground position, the base height is a separate command.
"""
from __future__ import annotations

import numpy as np


def position(distance_m, time_s, episode_length_s, window_s, coeff, dt):
    """#1: (1/T_r) / (1 + d^2) during the last T_r seconds. Its best episode sum is ``coeff``."""
    active = time_s > episode_length_s - window_s
    return np.where(active, coeff * dt / window_s / (1.0 + np.square(distance_m)), 0.0)


def position_precise(distance_m, time_s, episode_length_s, window_s, sigma_m, coeff, dt):
    """Beyond the paper: (1/T_r) exp(-(d / sigma)^2) during the last T_r seconds. Reward #1's
    1/(1 + d^2) is flat near the goal (0.74 of its best at 0.6 m, where a robot waiting in front
    of a step ends), so it pays little for the last half metre that decides success (20 cm);
    this kernel pays almost only inside it. Best episode sum ``coeff``."""
    active = time_s > episode_length_s - window_s
    return np.where(active, coeff * dt / window_s * np.exp(-np.square(distance_m / sigma_m)), 0.0)


def position_best_episode_sum(coeff):
    """Best possible episode sum of #1 (at the goal during the whole window)."""
    return coeff


def pos_bias(base_velocity_xy, to_goal_xy, coeff, dt, eps=1e-6):
    """#2: cos(angle between base velocity and direction to the goal); 0 if either vanishes."""
    v_norm = np.linalg.norm(base_velocity_xy, axis=-1)
    g_norm = np.linalg.norm(to_goal_xy, axis=-1)
    dot = np.sum(base_velocity_xy * to_goal_xy, axis=-1)
    valid = (v_norm > eps) & (g_norm > eps)
    cos = np.where(valid, dot / np.maximum(v_norm * g_norm, eps), 0.0)
    return coeff * dt * cos


def stall(speed_m_s, distance_m, stall_speed_m_s, near_goal_m, coeff, dt):
    """#3: -1 when slower than ``stall_speed`` while farther than ``near_goal`` from the goal."""
    stalled = (speed_m_s < stall_speed_m_s) & (distance_m > near_goal_m)
    return np.where(stalled, -coeff * dt, 0.0)


def speed_toward_goal(base_velocity_xy, to_goal_xy, distance_m):
    """The base's speed component toward the goal, v . g/|g| (m/s; negative when driving away),
    0 where the goal is reached (|g| = 0). For #3 with ``rewards.stall_on_progress``: a robot
    that drives to and fro before a riser is fast by |v| and slow by this."""
    distance = np.asarray(distance_m, dtype=np.float64)
    dot = np.sum(np.asarray(base_velocity_xy) * np.asarray(to_goal_xy), axis=-1)
    return np.where(distance > 0.0, dot / np.where(distance > 0.0, distance, 1.0), 0.0)


def face_goal(heading_to_goal_error_rad, distance_m, near_goal_m, coeff, dt):
    """#4: -|theta - theta_goal| while farther than ``near_goal``; theta_goal = bearing of the goal."""
    return np.where(distance_m > near_goal_m, -coeff * dt * np.abs(heading_to_goal_error_rad), 0.0)


def heading_near_goal(heading_error_rad, distance_m, near_goal_m, coeff, dt):
    """-|goal heading - yaw| within ``near_goal`` of the goal (where #4 stops facing the goal):
    what the heading error observation means, and a cost of spinning at the goal."""
    return np.where(distance_m <= near_goal_m, -coeff * dt * np.abs(heading_error_rad), 0.0)


def hold_heading(heading_error_rad, holding, coeff, dt):
    """-|goal heading - yaw| while the robot is told to hold position (a hold-position episode,
    or the hold phase of a hold-then-go one): hold the commanded heading, and turn in place to
    it. Why: after a 2 s hold ascento_stairs_v12 stood a median 0.34 rad (p90 0.83) off the
    heading it was spawned with, facing the step; it then climbed 45 % instead of 70 % at 14 cm.
    heading_near_goal's 0.1 per rad and second had not held it."""
    return np.where(holding, -coeff * dt * np.abs(heading_error_rad), 0.0)


def beside_goal(bearing_error_rad, distance_m, inner_m, near_goal_m, coeff, dt):
    """-|sin(bearing of the goal in the heading frame)| while ``inner_m`` < d <= ``near_goal``:
    the goal beside the robot costs, ahead or behind it is free (a wheeled biped drives both
    ways but cannot step sideways). Where #4 stops facing the goal (near_goal) this keeps the
    last half metre drivable. Why: ``ascento_brake_wip``'s other-terrains misses hover at the
    20 cm radius with the goal beside them (final bearing p50 1.19 rad), moving ~0.18 m in their
    last second without closing in."""
    active = (distance_m > inner_m) & (distance_m <= near_goal_m)
    return np.where(active, -coeff * dt * np.abs(np.sin(bearing_error_rad)), 0.0)


def yaw_rate_beyond(yaw_rate_rad_s, free_rad_s, coeff, dt):
    """Shaping: coeff * (|yaw rate| - free)^2 per second where |yaw rate| > free, else 0 (coeff
    < 0). ``free_rad_s`` 0 is the plain squared yaw rate. Why a free band: a cost on every yaw
    rate is paid at once by each turn toward the goal, whose gain (#1, #4) comes seconds later;
    the fresh start of 2026-12-18 learned under -0.05 w^2 never to turn (median bearing error
    1.8 rad held for the whole 6 s) and stopped 0.3-0.5 m beside its goals."""
    beyond = np.maximum(np.abs(np.asarray(yaw_rate_rad_s, dtype=np.float64)) - free_rad_s, 0.0)
    return coeff * dt * np.square(beyond)


def approach_speed(speed_m_s, distance_m, per_s, coeff, dt):
    """Shaping: coeff * (|v_xy| - k d)^2 per second where the speed exceeds k times the distance
    to the goal, else 0 (coeff < 0). A braking profile, v <= k d, reaches the goal in
    exponential time and never passes it; it costs nothing to stand still, to drive slowly, or
    to drive fast far from the goal. Why: v10's stair-mode-on misses on the other terrains
    arrive at 0.85-0.95 m/s, pass 7-19 cm from the goal at ~1.5 s and park 20-30 cm past it;
    reward #1's window (the last 2 s) pays for the correction only seconds later."""
    excess = np.maximum(np.asarray(speed_m_s, dtype=np.float64)
                        - per_s * np.asarray(distance_m, dtype=np.float64), 0.0)
    return coeff * dt * np.square(excess)


def retreat(base_velocity_xy, to_goal_xy, distance_m, near_goal_m, active, coeff, dt):
    """Shaping: coeff times the speed away from the goal, -max(0, -v . g/|g|) (m/s), while
    farther than ``near_goal`` from it and ``active`` (coeff < 0): each metre driven away costs
    ``-coeff``, a metre toward it is free. Reward #2 (pos_bias) priced that too, but it is
    switched off for good once #1 reaches half its best, and from then on a run-up costs only
    time. Why: the troughs of v18's fine-tunes (runs/a45's 17100 and 17200) back off more than
    30 cm before the riser in 77-90 % of their step trials, at every height alike (a blind actor
    decides at its spawn), and those trials climb 48 / 46 / 26 % at 14 / 18 / 22 cm against
    84 / 80 / 58 % for v18, which backs off in 10-13 %. ``distance_m`` is |to_goal_xy| (the
    caller has it); only d > near_goal_m > 0 is paid."""
    paid = np.asarray(active) & (distance_m > near_goal_m)
    toward = speed_toward_goal(base_velocity_xy, to_goal_xy, distance_m)
    return np.where(paid, coeff * dt * np.maximum(-toward, 0.0), 0.0)


def squared_norm(x, coeff, dt):
    """Shaping: coeff * |x|^2 per second (coeff < 0 is a penalty)."""
    return coeff * dt * np.sum(np.square(x), axis=-1)


def wheel_air_time(air_time_s, touchdown, threshold_s, active, coeff, dt):
    """Shaping (legged_gym's feet air time, for wheels): at each wheel's touchdown,
    ``air_time - threshold`` (a lift longer than the threshold earns, a bounce costs), summed
    over the wheels, where ``active`` (N,); ``air_time_s`` and ``touchdown`` are (N, wheels)."""
    per_wheel = np.where(touchdown, air_time_s - threshold_s, 0.0)
    return np.where(active, coeff * dt * per_wheel.sum(axis=-1), 0.0)


def update_air_time(air_time_s, in_contact, dt):
    """(touchdown, air time at touchdown, new air time), all (N, wheels): a wheel touches down
    when in contact after time in the air, with the air time counted up to this step (a lift
    seen during k steps counts k * dt); the count restarts at contact."""
    touchdown = in_contact & (air_time_s > 0.0)
    return (touchdown, np.where(touchdown, air_time_s, 0.0),
            np.where(in_contact, 0.0, air_time_s + dt))


def contact_count(in_contact, coeff, dt):
    """Shaping (legged_gym's collision): coeff per second per body in contact; ``in_contact``
    (N, bodies) bool."""
    return coeff * dt * np.count_nonzero(in_contact, axis=-1)


def thigh_clearance(clearance_m, margin_m, active, coeff, dt):
    """Shaping (beyond the paper): coeff per second per thigh, scaled by how far its clearance
    above the terrain falls short of ``margin_m``: 0 at the margin and beyond, 1 at contact and
    below. ``clearance_m`` (N, thighs), m; ``active`` (N,) bool."""
    return coeff * dt * thigh_shortfall(clearance_m, margin_m, active)


def thigh_shortfall(clearance_m, margin_m, active):
    """(N,): the thighs' summed shortfall below ``margin_m``, each clip(1 - c / margin, 0, 1);
    0 on inactive envs."""
    shortfall = np.clip(1.0 - np.asarray(clearance_m) / margin_m, 0.0, 1.0).sum(axis=-1)
    return np.where(active, shortfall, 0.0)


def potential_change(potential_now, potential_before):
    """Potential-based shaping (Ng et al. 1999, gamma ~ 1): the step pays the change of the
    potential; an episode's sum telescopes to its last potential minus its first, so holding a
    state earns or costs nothing. NaN before = the episode's first step: nothing."""
    change = np.asarray(potential_now) - np.asarray(potential_before)
    return np.where(np.isfinite(change), change, 0.0)


def base_height(height_m, command_m, coeff, dt):
    return coeff * dt * np.square(height_m - command_m)


class PosBiasSwitch:
    """Reward #2 is on until the running mean of #1 per episode reaches a fraction of its best.

    Every finished episode counts (a fall contributes what it earned). Once off it stays off;
    ``switched_off_now`` stays set until the caller reads it with ``consume_switch_event``.
    """

    def __init__(self, best_episode_sum: float, fraction: float, window_episodes: int):
        self.threshold = best_episode_sum * fraction
        self.window = int(window_episodes)
        self.history: list[float] = []
        self.active = True
        self.switched_off_now = False

    def update(self, finished_episode_position_sums: np.ndarray, columns=None) -> None:
        """``columns`` (the finished episodes' curriculum columns) is ignored: one switch for all."""
        if not self.active or len(finished_episode_position_sums) == 0:
            return
        self.history.extend(float(v) for v in finished_episode_position_sums)
        self.history = self.history[-self.window:]
        if len(self.history) >= self.window and self.running_mean >= self.threshold:
            self.active = False
            self.switched_off_now = True

    def consume_switch_event(self) -> bool:
        happened, self.switched_off_now = self.switched_off_now, False
        return happened

    def active_envs(self, columns: np.ndarray) -> np.ndarray:
        """(N,) bool: where #2 is paid, for envs on ``columns``."""
        return np.full(np.shape(columns), self.active)

    def describe(self) -> str:
        return f"running mean of #1 {self.running_mean:.2f} >= {self.threshold:.2f}"

    @property
    def running_mean(self) -> float:
        return float(np.mean(self.history)) if self.history else 0.0

    def state_dict(self) -> dict:
        return {"history": list(self.history), "active": self.active}

    def load_state_dict(self, state: dict) -> None:
        if "per_column" in state:
            raise ValueError("the checkpoint switched reward #2 per curriculum column; resume "
                             "with rewards.pos_bias_per_column: true")
        self.history = list(state["history"])
        self.active = bool(state["active"])


class ColumnPosBiasSwitch:
    """Reward #2's switch per curriculum column (``rewards.pos_bias_per_column``): each column
    keeps #2 until the running mean of #1 over its own episodes reaches the fraction of the
    best, by ``PosBiasSwitch``'s rule. Beyond the paper, which has one switch for all columns:
    a fresh start turned #2 off at iteration 64 (flat tiles pay #1 early), before a stairs tile
    had paid anything."""

    def __init__(self, num_columns: int, best_episode_sum: float, fraction: float,
                 window_episodes: int):
        self.switches = [PosBiasSwitch(best_episode_sum, fraction, window_episodes)
                         for _ in range(num_columns)]
        self.threshold = self.switches[0].threshold
        self.switched_columns: list[int] = []  # since the last consume_switch_event
        self.last_switched_columns: list[int] = []  # what describe() names
        # Set when a checkpoint with one switch for all columns was loaded: every column starts
        # its own switch afresh (on), whatever the old switch said.
        self.restarted_from_single_switch = False

    def update(self, finished_episode_position_sums: np.ndarray, columns: np.ndarray) -> None:
        sums = np.asarray(finished_episode_position_sums, dtype=np.float64)
        columns = np.asarray(columns)
        if sums.shape != columns.shape:
            raise ValueError(f"{sums.shape} episode sums for {columns.shape} columns")
        for c in np.unique(columns):
            switch = self.switches[int(c)]
            switch.update(sums[columns == c])
            if switch.consume_switch_event():
                self.switched_columns.append(int(c))

    @property
    def active(self) -> bool:
        return any(s.active for s in self.switches)

    def active_envs(self, columns: np.ndarray) -> np.ndarray:
        return np.array([s.active for s in self.switches])[np.asarray(columns)]

    def consume_switch_event(self) -> bool:
        self.last_switched_columns, self.switched_columns = self.switched_columns, []
        return bool(self.last_switched_columns)

    def describe(self) -> str:
        text = ", ".join(f"column {c} (running mean of #1 {self.switches[c].running_mean:.2f})"
                         for c in self.last_switched_columns)
        on = [c for c, s in enumerate(self.switches) if s.active]
        return f"{text} >= {self.threshold:.2f}; still on for columns {on}"

    def state_dict(self) -> dict:
        return {"per_column": [s.state_dict() for s in self.switches]}

    def load_state_dict(self, state: dict) -> None:
        if "per_column" not in state:
            self.restarted_from_single_switch = True
            return
        if len(state["per_column"]) != len(self.switches):
            raise ValueError(f"the checkpoint has reward #2 switches for {len(state['per_column'])} "
                             f"columns, this terrain {len(self.switches)}")
        for switch, saved in zip(self.switches, state["per_column"]):
            switch.load_state_dict(saved)
