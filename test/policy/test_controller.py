"""One tick end to end without ROS: commands per state, shadow mode, faults from the network."""
import numpy as np
import pytest

from ascento_core.robot import load_robot
from ascento_policy.controller import PolicyController
from ascento_policy.model import load_actor
from ascento_policy.observation import ImuSample, JointSample, TeleopCommand
from ascento_policy.safety import State, TeleopPhase
from ascento_policy.settings import PolicySettings, SafetySettings

DEFAULT = load_robot().default_position_rad
MEASURED = DEFAULT + np.array([0.2, -0.4, 0.2, -0.4, 0.0, 0.0])


def controller(actor_path, mode="normal", **safety):
    settings = PolicySettings(mode=mode, safety=SafetySettings(stand_up_time_s=1.0, **safety))
    return PolicyController(load_actor(actor_path, load_robot()), load_robot(), settings)


def samples(t, position=MEASURED, gyro=(0.0, 0.0, 0.0)):
    return (ImuSample(t, np.array([1.0, 0, 0, 0]), np.array(gyro, float), np.array([0, 0, 9.81])),
            JointSample(t, np.array(position, float), np.zeros(6)))


def tick(c, t, teleop_s=None, **kwargs):
    imu, joints = samples(t, **kwargs)
    return c.tick(t, imu, joints, TeleopCommand(), t if teleop_s is None else teleop_s)


def run_until(c, t_end, t=0.0, **kwargs):
    result = None
    while t <= t_end + 1e-9:
        result = tick(c, t, **kwargs)
        t = round(t + 0.02, 10)
    return result, t


def test_damping_command_before_start(torchscript_actor):
    c = controller(torchscript_actor)
    result = tick(c, 0.0)
    assert result.state == State.DAMPING and result.command.damping
    assert result.observation.shape == (27,) and result.raw_action.shape == (6,)
    assert result.command.stamp_s == 0.0


def test_stand_up_then_policy_targets(torchscript_actor):
    c = controller(torchscript_actor)
    tick(c, 0.0)
    assert c.safety.request_start(0.0)[0]
    start = tick(c, 0.02)
    assert start.state == State.STAND_UP and not start.command.damping
    # 0.02 s of a 1 s stand-up: 2 % of the way from the measured pose to the default pose.
    expected = MEASURED[:4] + 0.02 * (DEFAULT[:4] - MEASURED[:4])
    np.testing.assert_allclose(start.command.position_rad[:4], expected)
    result, t = run_until(c, 1.0, 0.04)
    assert result.state == State.RUNNING
    assert [tr.text for tr in c.safety.transitions][-1].startswith("RUNNING: stand-up complete")
    result = tick(c, t)
    decoder = c.decoder
    np.testing.assert_allclose(result.command.position_rad,
                               decoder.decode(decoder.clip(result.raw_action)).position_rad)
    # The clipped action is fed back as last_action in the next tick's observation.
    following = tick(c, round(t + 0.02, 10))
    np.testing.assert_allclose(following.observation[-6:], np.clip(result.raw_action, -5, 5),
                               rtol=1e-6)


def test_shadow_never_commands_but_publishes_what_it_would(torchscript_actor):
    c = controller(torchscript_actor, mode="shadow")
    results = [tick(c, 0.0)]
    c.safety.request_start(0.0)
    results += [tick(c, 0.02 * k) for k in range(1, 20)]
    assert all(r.command is None for r in results)
    assert results[-1].state == State.SHADOW
    assert results[-1].shadow_command is not None and not results[-1].shadow_command.damping
    assert results[-1].raw_action is not None


def test_network_with_non_finite_output_is_refused_at_startup(tmp_path):
    import torch
    from policy_actors import small_mlp, write_actor

    net = small_mlp()
    with torch.no_grad():
        net[2].bias[3] = float("inf")
        net[2].weight[3].zero_()
    # An inf bias makes every output inf: the startup probe must see it.
    with pytest.raises(Exception, match="not finite"):
        load_actor(write_actor(tmp_path, "onnx", net), load_robot())


class NanNetwork:
    kind, input_size, output_size = "test", 27, 6

    def __call__(self, observation):
        return np.array([0.0, np.nan, 0.0, 0.0, 0.0, 0.0])


def test_non_finite_action_at_runtime_goes_to_damping(torchscript_actor):
    c = controller(torchscript_actor)
    tick(c, 0.0)
    c.safety.request_start(0.0)
    c.network = NanNetwork()
    result = tick(c, 0.02)
    assert result.state == State.DAMPING and result.command.damping
    assert [t.text for t in result.transitions] == [
        "STAND_UP: policy/start", "DAMPING: action is not finite: [0.0, nan, 0.0, 0.0, 0.0, 0.0]"]


class ExplodingNetwork:
    kind, input_size, output_size = "test", 27, 6

    def __init__(self, actor, fail_after):
        self.inner, self.calls, self.fail_after = actor.network, 0, fail_after

    def __call__(self, observation):
        self.calls += 1
        if self.calls > self.fail_after:
            raise RuntimeError("CUDA error: out of memory")
        return self.inner(observation)


def test_inference_error_goes_to_damping(torchscript_actor):
    c = controller(torchscript_actor)
    c.network = ExplodingNetwork(c.actor, fail_after=3)
    tick(c, 0.0)
    c.safety.request_start(0.0)
    tick(c, 0.02)
    tick(c, 0.04)
    result = tick(c, 0.06)
    assert result.state == State.DAMPING and result.command.damping
    assert [t.text for t in result.transitions] == [
        "DAMPING: inference error: RuntimeError: CUDA error: out of memory"]


def test_teleop_loss_lowers_the_height_command_then_damps(torchscript_actor):
    c = controller(torchscript_actor, teleop_hold_after_s=0.1, teleop_stop_after_s=0.2,
                   controlled_stop_time_s=0.2)
    tick(c, 0.0)
    c.safety.request_start(0.0)
    result, t = run_until(c, 1.0, 0.02, teleop_s=0.0)
    assert result.state == State.RUNNING
    teleop_last = t - 0.02
    hold = tick(c, round(teleop_last + 0.14, 10), teleop_s=teleop_last)
    assert hold.teleop_phase == TeleopPhase.HOLD
    stop = tick(c, round(teleop_last + 0.3, 10), teleop_s=teleop_last)
    assert stop.teleop_phase == TeleopPhase.STOPPING
    height = stop.observation[9]
    assert 0.30 < height < 0.463  # half way from the default height to the minimum
    end = tick(c, round(teleop_last + 0.42, 10), teleop_s=teleop_last)
    assert end.state == State.DAMPING and end.command.damping
    assert end.transitions[-1].reason.startswith("teleop lost for")


def test_rehearsal_before_a_tick_changes_nothing_the_tick_does(torchscript_actor):
    """The realtime loop's cache warm-up: rehearsing every tick (also with a goal beyond the
    clip, which counts) must give the same commands, observations and counters as not."""
    plain, rehearsed = controller(torchscript_actor), controller(torchscript_actor)
    far_goal = TeleopCommand(goal_xy_m=np.array([5.0, 0.0]), height_command_m=0.42)
    t, seen = 0.0, set()
    while t <= 1.5:
        position = MEASURED + 0.05 * np.sin(t * 7.0)
        imu, joints = samples(t, position=position, gyro=(0.1, -0.2, 0.05))
        rehearsed.rehearse(imu, joints, far_goal)
        a, b = (c.tick(t, imu, joints, far_goal, t) for c in (plain, rehearsed))
        if t == 0.0:
            assert all(c.safety.request_start(t)[0] for c in (plain, rehearsed))
        assert a.state == b.state
        seen.add(a.state)
        for x, y in ((a.observation, b.observation), (a.raw_action, b.raw_action)):
            assert (x is None) == (y is None) and (x is None or np.array_equal(x, y))
        assert (a.command is None) == (b.command is None)
        if a.command is not None and not a.command.damping:
            assert np.array_equal(a.command.position_rad, b.command.position_rad)
        t = round(t + 0.02, 10)
    assert State.RUNNING in seen, plain.safety.transitions
    assert vars(plain.builder.counters) == vars(rehearsed.builder.counters)
    assert vars(plain.decoder.counters) == vars(rehearsed.decoder.counters)
    assert plain.builder.counters.goal_direction_clipped > 0
