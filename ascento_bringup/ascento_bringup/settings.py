"""Schemas of ``config/bringup.yaml`` (loaded with ``ascento_core.config``)."""
from __future__ import annotations

from dataclasses import dataclass

from ascento_core.config import ConfigError, field, in_range, load_config_file, positive
from ascento_core.paths import config_file

from ascento_bringup.supervisor import SupervisorSettings


@dataclass
class SupervisorConfig:
    sigint_timeout_s: float = field(5.0, "after SIGINT, wait this long for a child to end before "
                                    "SIGTERM", check=positive)
    sigterm_timeout_s: float = field(3.0, "after SIGTERM, wait this long before SIGKILL",
                                     check=positive)
    stop_pause_s: float = field(0.3, "pause between stopping one rank and the next (policy, "
                                "operator side, motor side): longer than the motor side's command "
                                "timeout (0.1 s), so the motors are damping before their driver "
                                "stops", check=in_range(0.0, 5.0))

    def settings(self) -> SupervisorSettings:
        return SupervisorSettings(sigint_timeout_s=self.sigint_timeout_s,
                                  sigterm_timeout_s=self.sigterm_timeout_s,
                                  stop_pause_s=self.stop_pause_s)


def _optional_height(value):
    return None if value is None or 0.1 <= value <= 1.0 else "must be null or within [0.1, 1.0]"


@dataclass
class DemoConfig:
    seed: int = field(0, "sim seed (terrain, noise; the sequence itself starts a period or two "
                      "apart between runs, at the policy's RUNNING)")
    step_height_m: float = field(0.14, "riser height of the single step (terrain.kind=step)",
                                 check=in_range(0.05, 0.30))
    step_x_m: float = field(0.0, "riser position along world x", check=in_range(-2.0, 2.0))
    spawn_x_m: float = field(-0.6, "spawn x in the world: in front of the riser, as training's "
                             "spawn_distance_to_step_m (0.3-1.0 m)", check=in_range(-3.5, 3.5))
    goal_x_m: float = field(0.5, "goal x in the world: on top, as training's goal_beyond_top_edge_m "
                            "(0.3-0.8 m past the edge)", check=in_range(-3.5, 3.5))
    goal_y_m: float = field(0.0, "goal y in the world", check=in_range(-3.5, 3.5))
    goal_yaw_rad: float = field(0.0, "heading to hold at the goal (world yaw; 0 = facing +x, up "
                                "the step)", check=in_range(-3.1416, 3.1416))
    height_command_m: float | None = field(None, "base height command (goal_pose position.z); "
                                           "null = the robot model's default base height",
                                           check=_optional_height)
    policy_stand_up_time_s: float = field(
        0.02, "the policy's safety.stand_up_time_s in the demo: the sim spawns the robot upright "
        "in the default pose, as training's episodes start, so the actor balances from its first "
        "period (a 2 s soft start without balance tips a wheeled biped over)", check=positive)
    hold_s: float = field(2.0, "sim seconds of 'hold position' (goal 0, 0; stair mode off) at "
                          "the start", check=in_range(0.0, 60.0))
    hold_stair_mode: bool = field(False, "stair_mode during the hold (the robot stands on flat "
                                  "ground in front of the step; it is switched on with the goal)")
    climb_s: float = field(10.0, "sim seconds allowed for reaching the goal on top (stair mode on)",
                           check=in_range(0.5, 120.0))
    heartbeat_rate_hz: float = field(20.0, "goal_pose heartbeat rate (sim time)",
                                     check=in_range(10.0, 100.0))
    reach_radius_m: float = field(0.2, "goal reached: horizontal base distance to the goal below "
                                  "this (training's success_radius_m)", check=positive)
    settle_s: float = field(1.0, "the goal counts as reached after staying within reach_radius_m "
                            "this long; the demo then ends early", check=in_range(0.0, 10.0))
    table_period_s: float = field(0.5, "one table row per this many sim seconds", check=positive)
    fall_tilt_rad: float = field(1.05, "fell: base tilt (angle of base z from world z) above "
                                 "this (training's max_tilt_rad)", check=in_range(0.2, 3.0))
    fall_min_height_m: float = field(0.15, "fell: base height above the ground it stands over "
                                     "below this (training's min_base_height_m)",
                                     check=in_range(0.0, 0.5))
    fall_support_reach_m: float = field(0.25, "the ground the base stands over is the lowest "
                                        "terrain at the base and this far ahead, behind, left "
                                        "and right of it (training's low_base_support_reach_m)",
                                        check=in_range(0.0, 1.0))
    end_on_fall: bool = field(True, "end the demo fall_linger_s after a fall instead of running "
                              "the rest of the sequence")
    fall_linger_s: float = field(1.0, "sim seconds shown after a fall before the demo ends",
                                 check=in_range(0.0, 10.0))
    wall_timeout_s: float = field(300.0, "the monitor gives up after this much wall time (a stuck "
                                  "sim or policy)", check=positive)
    start_wait_s: float = field(120.0, "wall time the monitor waits for the first ground truth "
                                "and policy state", check=positive)

    def validate(self):
        if not self.goal_x_m > self.step_x_m:
            return f"goal_x_m: must be past the riser step_x_m={self.step_x_m} (on top of the step)"
        if not self.spawn_x_m < self.step_x_m:
            return f"spawn_x_m: must be in front of the riser step_x_m={self.step_x_m}"
        return None

    def terrain_params(self) -> dict:
        return {"height_m": self.step_height_m, "step_x_m": self.step_x_m}

    def sequence_s(self) -> float:
        return self.hold_s + self.climb_s


@dataclass
class BringupConfig:
    supervisor: SupervisorConfig = field(SupervisorConfig(), "process supervision")
    demo: DemoConfig = field(DemoConfig(), "the full-stack demo (ascento demo)")


def load_bringup_config(path: str | None = None, overrides: dict | None = None) -> BringupConfig:
    source = path or config_file("ascento_bringup", "bringup.yaml")
    return load_config_file(BringupConfig, source, section="bringup", overrides=overrides)


def parse_overrides(items: list[str], prefix: str = "") -> dict:
    """``KEY=VALUE`` strings (values parsed as YAML) -> a nested mapping under ``prefix``."""
    import yaml

    from ascento_core.config import deep_merge

    result: dict = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE")
        key, value = item.split("=", 1)
        parts = [p for p in (prefix + key.strip()).split(".") if p]
        nested: dict = {}
        cursor = nested
        for part in parts[:-1]:
            cursor = cursor.setdefault(part, {})
        cursor[parts[-1]] = yaml.safe_load(value)
        result = deep_merge(result, nested)
    return result
