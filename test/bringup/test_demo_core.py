"""Pure parts of the bring-up: the demo's goal script and monitor, actor choice, process lists."""
import math
import os
import time

import numpy as np
import pytest

from ascento_core.config import ConfigError
from ascento_core.math3d import quat_from_axis_angle, quat_from_yaw
from ascento_core.terrain import make_terrain

from ascento_bringup.actors import ActorNotFoundError, default_actor, newest_actor
from ascento_bringup.demo_core import (CLIMB, DONE, HOLD, DemoMonitorCore, GoalScript,
                                       GroundTruthSample, format_verdict)
from ascento_bringup.settings import load_bringup_config, parse_overrides
from ascento_bringup.stack import (RANK_MOTOR_SIDE, RANK_POLICY, PolicyOptions, demo_stack,
                                   robot_stack, sim_stack)

UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])


def demo_config(**overrides):
    return load_bringup_config(overrides={"demo": overrides}).demo


def test_goal_script_holds_then_steers_to_the_goal_in_the_heading_frame():
    config = demo_config(hold_s=2.0, climb_s=5.0, goal_x_m=0.5, goal_y_m=0.0)
    script = GoalScript(config, default_height_m=0.46)
    hold = script.command(1.0, np.array([-0.6, 0.0, 0.46]), UPRIGHT)
    assert (hold.phase, hold.goal_xy_m, hold.stair_mode, hold.height_m) == (HOLD, (0.0, 0.0),
                                                                             False, 0.46)
    ahead = script.command(2.0, np.array([-0.6, 0.0, 0.46]), UPRIGHT)
    assert ahead.phase == CLIMB and ahead.stair_mode
    np.testing.assert_allclose(ahead.goal_xy_m, (1.1, 0.0), atol=1e-12)  # unclipped
    # Robot turned left by 90 deg: the goal straight ahead in the world lies to its right.
    turned = script.command(3.0, np.array([0.0, 0.0, 0.6]), quat_from_yaw(np.array(math.pi / 2)))
    np.testing.assert_allclose(turned.goal_xy_m, (0.0, -0.5), atol=1e-12)
    assert turned.heading_error_rad == pytest.approx(-math.pi / 2)
    assert script.phase_at(7.0) == DONE


def test_phase_boundaries_and_table_rows_agree_on_float_stamp_differences():
    """A sample meant for t = 3.0 s arrives as 1002.02 - 999.02 = 2.9999999999999; the row the
    table prints at "3.0" must be in the phase that starts at 3.0 (a CI run printed 'climb')."""
    config = demo_config(hold_s=1.0, climb_s=2.0)
    script = GoalScript(config, 0.46)
    t = (1002.02 - 999.02) - 1e-12
    assert t < 3.0 and script.phase_at(t) == DONE and script.phase_at(1.0 - 1e-12) == CLIMB
    core = monitor(hold_s=1.0, climb_s=2.0, end_on_fall=False)
    rows = [core.observe(sample(k * 0.5 - 1e-12, -0.6)) for k in range(7)]
    assert [r.phase for r in rows] == [HOLD] * 2 + [CLIMB] * 4 + [DONE]
    assert core.finished_because == "sequence complete"


def test_config_height_command_and_validation():
    assert GoalScript(demo_config(height_command_m=0.35), 0.46).height_m == 0.35
    with pytest.raises(ConfigError, match="goal_x_m"):
        demo_config(goal_x_m=-0.1)
    with pytest.raises(ConfigError, match="demo.step_height_m"):
        demo_config(step_height_m=0.5)
    assert parse_overrides(["demo.hold_s=1", "demo.end_on_fall=false"]) == {
        "demo": {"hold_s": 1, "end_on_fall": False}}


def monitor(**overrides):
    config = demo_config(**overrides)
    terrain = make_terrain("step", seed=0, **config.terrain_params())
    return DemoMonitorCore(config, GoalScript(config, 0.46), terrain)


def sample(t, x, z=0.46, quat=UPRIGHT):
    return GroundTruthSample(t, np.array([x, 0.0, z]), quat)


def test_monitor_reports_a_reached_goal_after_settling_and_ends_early():
    core = monitor(hold_s=1.0, climb_s=10.0, reach_radius_m=0.2, settle_s=0.5,
                   table_period_s=0.5)
    for k in range(0, 201):
        t = k * 0.02
        x = -0.6 + min(1.0, max(0.0, t - 1.0) * 0.5)   # drives from -0.6 to 0.4 over 2 s
        core.observe(sample(t, x, z=0.46 + (0.14 if x > 0 else 0.0)))
        if core.finished_because:
            break
    verdict = core.verdict()
    assert verdict.reached and not verdict.fell and verdict.success
    assert core.finished_because == "goal reached"
    # within 0.2 m of x=0.5 from x=0.3 (t=2.8 s); settled 0.5 s later
    assert verdict.reached_at_s == pytest.approx(2.8, abs=0.03)
    assert t == pytest.approx(3.3, abs=0.03)
    assert [r.t_s for r in core.rows] == pytest.approx([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
    assert "SUCCESS" in format_verdict(verdict, core.config)


def test_monitor_needs_the_goal_held_for_the_settle_time_and_says_so():
    # Within reach only for the last 0.2 s of the sequence: closer than the radius, not reached.
    core = monitor(hold_s=0.5, climb_s=1.0, reach_radius_m=0.2, settle_s=0.5)
    for k in range(0, 200):
        t = k * 0.02
        core.observe(sample(t, 0.45 if t >= 1.3 else -0.6))
        if core.finished_because:
            break
    verdict = core.verdict()
    assert core.finished_because == "sequence complete" and not verdict.reached
    assert verdict.min_distance_m < 0.2
    assert "needs 0.20 m held for 0.5 s" in format_verdict(verdict, core.config)


def test_verdict_names_the_policys_reason_for_stopping():
    core = monitor(hold_s=0.5, climb_s=1.0)
    core.observe(sample(0.0, -0.6))
    core.policy_stopped_because = "yaw rate -13.3 rad/s beyond the limit 8 rad/s for 0.50 s (spinning)"
    text = format_verdict(core.verdict(), core.config)
    assert text.endswith("; the policy stopped: yaw rate -13.3 rad/s beyond the limit 8 rad/s "
                         "for 0.50 s (spinning)")
    assert "the policy stopped" not in format_verdict(monitor(hold_s=0.5).verdict(),
                                                      core.config)


def test_monitor_detects_a_fall_by_tilt_and_by_height_above_the_terrain():
    core = monitor(hold_s=1.0, climb_s=5.0, end_on_fall=True, fall_linger_s=0.5)
    tipped = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), np.array(1.2))
    core.observe(sample(0.0, -0.6))
    core.observe(sample(0.3, -0.6, quat=tipped))
    assert core.fell_at_s == 0.3 and core.finished_because is None
    core.observe(sample(0.8, -0.6, quat=tipped))
    assert core.finished_because == "fell"
    assert core.rows[-1].pitch_deg == pytest.approx(math.degrees(1.2))
    # Upright but low: 0.2 m above the ground is fine in front of the step, a fall on top of it.
    low = monitor(fall_min_height_m=0.15)
    low.observe(sample(0.0, -0.5, z=0.2))
    assert low.fell_at_s is None
    low.observe(sample(0.1, 0.5, z=0.2))
    assert low.fell_at_s == 0.1
    verdict = low.verdict()
    assert not verdict.success and "FELL" in format_verdict(verdict, low.config)


def test_monitor_runs_the_whole_sequence_when_asked_to_ignore_falls():
    core = monitor(hold_s=0.5, climb_s=1.0, end_on_fall=False)
    tipped = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), np.array(1.5))
    for k in range(100):
        core.observe(sample(k * 0.02, -0.6, quat=tipped))
        if core.finished_because:
            break
    assert core.finished_because == "sequence complete"
    assert [r.phase for r in core.rows] == [HOLD, CLIMB, CLIMB, DONE]


def write_actor(folder, network="actor.onnx"):
    folder.mkdir(parents=True)
    (folder / network).write_bytes(b"net")
    (folder / "metadata.json").write_text("{}")


def test_newest_actor_is_the_last_metadata_written(tmp_path):
    assert newest_actor(tmp_path / "absent") is None
    assert newest_actor(tmp_path) is None
    (tmp_path / "no_metadata").mkdir()
    (tmp_path / "no_metadata" / "actor.onnx").write_bytes(b"net")
    assert newest_actor(tmp_path) is None
    write_actor(tmp_path / "zz_old")
    write_actor(tmp_path / "aa_new", network="actor.pt")
    old = time.time() - 100
    os.utime(tmp_path / "zz_old" / "metadata.json", (old, old))
    choice = newest_actor(tmp_path)
    assert choice.folder == tmp_path / "aa_new"
    assert choice.model_path == tmp_path / "aa_new" / "actor.pt"
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "metadata.json").write_text("{}")
    with pytest.raises(ActorNotFoundError, match="no actor network"):
        newest_actor(tmp_path)


def test_process_lists_start_motor_side_first_stop_policy_first_one_environment(tmp_path):
    env = {"ROS_DOMAIN_ID": "17", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    policy = PolicyOptions(tmp_path / "actor.onnx", auto_start=True)
    sim = sim_stack(policy=policy, sim_overrides=["clock_mode=realtime"], teleop_device="/dev/js9",
                    teleop=True, record_bag=str(tmp_path / "bag"), env=env)
    assert [c.name for c in sim] == ["record", "sim", "policy", "teleop"]
    robot = robot_stack(policy=policy, can_config=None, can_interface="virtual",
                        teleop_device=None, teleop=False, record_bag=None, env=env)
    assert [c.name for c in robot] == ["can", "policy"]
    for stack in (sim, robot):
        ranks = {c.name: c.stop_rank for c in stack}
        assert ranks["policy"] == RANK_POLICY == min(ranks.values())
        assert max(ranks.values()) == RANK_MOTOR_SIDE
        assert all(c.env == env for c in stack)
    essential = {c.name: c.essential for c in sim}
    assert essential == {"record": False, "sim": True, "policy": True, "teleop": False}
    assert sim[3].argv[-2:] == ["--device", "/dev/js9"]
    assert "--auto-start" in sim[2].argv and "--sim-time" not in sim[2].argv
    assert robot[0].argv[-2:] == ["--interface", "virtual"]

    demo = demo_config()
    children = demo_stack(demo=demo, model_path=tmp_path / "actor.onnx", bringup_config=None,
                          bringup_overrides=["demo.hold_s=1"], policy_overrides=[], env=env)
    assert [c.name for c in children] == ["sim", "policy", "demo"]
    sim_args = " ".join(children[0].argv)
    for expected in ("clock_mode=lockstep", "terrain.kind=step", "terrain.params.height_m=0.14",
                     "spawn.x_m=-0.6"):
        assert expected in sim_args
    # the operator starts the policy (policy/start) once it has discovered everything
    assert "--sim-time" in children[1].argv and "--auto-start" not in children[1].argv
    assert f"safety.stand_up_time_s={demo.policy_stand_up_time_s}" in children[1].argv
    assert children[2].result_source and children[2].argv[-2:] == ["--set", "demo.hold_s=1"]


def test_a_base_crossing_the_step_edge_at_ride_height_is_not_a_fall():
    # Just past the riser (x = 0), upright, 0.1 m above the step's top with the wheels still
    # below: the point under the base says "low"; the ground it stands over is the floor.
    step_top = make_terrain("step", seed=0, **demo_config().terrain_params()).info["top_height_m"]
    crossing = monitor()
    crossing.observe(sample(0.0, 0.05, z=step_top + 0.1))
    assert crossing.fell_at_s is None
    point = monitor(fall_support_reach_m=0.0)
    point.observe(sample(0.0, 0.05, z=step_top + 0.1))
    assert point.fell_at_s == 0.0


def test_the_default_actor_is_the_one_named_in_DEFAULT_else_the_newest(tmp_path):
    write_actor(tmp_path / "a_named")
    write_actor(tmp_path / "b_newer")
    old = time.time() - 100
    os.utime(tmp_path / "a_named" / "metadata.json", (old, old))
    assert default_actor(tmp_path).folder == tmp_path / "b_newer"  # no DEFAULT: the newest
    (tmp_path / "DEFAULT").write_text("a_named\n")
    assert default_actor(tmp_path).folder == tmp_path / "a_named"
    (tmp_path / "DEFAULT").write_text("gone\n")
    with pytest.raises(ActorNotFoundError, match="names 'gone'"):
        default_actor(tmp_path)
    (tmp_path / "DEFAULT").write_text("../elsewhere\n")
    with pytest.raises(ActorNotFoundError, match="one folder name"):
        default_actor(tmp_path)


def test_the_shipped_DEFAULT_names_a_shipped_actor():
    from ascento_bringup.actors import DEFAULT_FILE, actors_dir
    assert (actors_dir() / DEFAULT_FILE).is_file()
    assert default_actor().folder.name == (actors_dir() / DEFAULT_FILE).read_text().strip()


def test_the_shipped_DEFAULT_actor_does_not_spin_by_its_recorded_evaluation():
    """What ``./run demo`` and ``./run bringup`` run must not turn in place (docs/training.md,
    "Known defect": every actor up to v9 spins at ~14 rad/s): its metadata's evaluation of the
    paper's protocol measures the spin in every cell, and no cell has more than 1 % of trials
    with a mean |yaw rate| above 2 rad/s."""
    import json

    metadata = json.loads((default_actor().folder / "metadata.json").read_text())
    cells = metadata["evaluation"]["cells"]
    assert cells, "the DEFAULT actor ships without an evaluation"
    unmeasured = [c["terrain"] for c in cells if "spinning_rate" not in c]
    assert not unmeasured, f"cells without a spin measurement: {unmeasured}"
    spinning = {(c["terrain"], c.get("height_m"), c["stair_mode"]): c["spinning_rate"]
                for c in cells if c["spinning_rate"] > 0.01}
    assert not spinning, f"cells with more than 1 % spinning trials: {spinning}"
