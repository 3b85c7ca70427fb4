"""Every transition of the safety state machine and its reason (pure, clock passed in)."""
import pytest

from ascento_policy.safety import SafetySupervisor, SensorHealth, State, TeleopPhase
from ascento_policy.settings import SafetySettings

PERIOD = 0.02


def fresh(now, **kwargs):
    return SensorHealth(imu_stamp_s=now, joints_stamp_s=now, tilt_rad=0.0, **kwargs)


def supervisor(shadow=False, **settings):
    return SafetySupervisor(SafetySettings(**settings), PERIOD, shadow=shadow)


def running(stand_up_time_s=1.0, **settings):
    s = supervisor(stand_up_time_s=stand_up_time_s, **settings)
    s.check_inputs(0.0, fresh(0.0))
    assert s.request_start(0.0) == (True, "STAND_UP: policy/start")
    s.check_inputs(0.5, fresh(0.5))
    assert s.state == State.STAND_UP and s.stand_up_fraction(0.5) == pytest.approx(0.5)
    s.check_inputs(1.0, fresh(1.0))
    assert s.state == State.RUNNING
    assert s.transitions[-1].text == "RUNNING: stand-up complete after 1.00 s"
    return s


def test_starts_in_damping_and_refuses_start_without_sensors():
    s = supervisor()
    assert s.state == State.DAMPING and s.transitions[0].text == "DAMPING: startup"
    assert s.request_start(0.0) == (False, "refused: no sensor data yet")
    s.check_inputs(0.0, SensorHealth(None, 0.0))
    assert s.request_start(0.0) == (False, "refused: no IMU sample received")
    assert s.counters.faults["start_refused"] == 2


def test_damping_stand_up_running():
    s = running()
    assert [t.state for t in s.transitions] == [State.DAMPING, State.STAND_UP, State.RUNNING]
    assert s.request_start(1.1) == (False, "refused: already RUNNING")


def test_stop_service():
    s = running()
    assert s.request_stop(1.2) == (True, "DAMPING: policy/stop")
    assert s.state == State.DAMPING


def test_stale_imu_after_three_periods():
    s = running()
    s.check_inputs(1.06, SensorHealth(1.0, 1.06, tilt_rad=0.0))  # exactly 3 periods: fine
    assert s.state == State.RUNNING
    s.check_inputs(1.08, SensorHealth(1.0, 1.08, tilt_rad=0.0))
    assert s.state == State.DAMPING
    assert s.transitions[-1].text == "DAMPING: IMU is 80.0 ms old (limit 3 periods = 60.0 ms)"
    assert s.counters.faults["stale_imu"] == 1


def test_stale_joints():
    s = running()
    s.check_inputs(1.1, SensorHealth(1.1, 1.0, tilt_rad=0.0))
    assert s.transitions[-1].text == "DAMPING: joint_states is 100.0 ms old (limit 3 periods = 60.0 ms)"


def test_non_finite_input():
    s = running()
    s.check_inputs(1.02, fresh(1.02, input_fault="imu.angular_velocity is not finite: [nan, 0, 0]"))
    assert s.transitions[-1].text == "DAMPING: imu.angular_velocity is not finite: [nan, 0, 0]"
    assert s.counters.faults["non_finite_input"] == 1


def test_non_finite_output_and_inference_error():
    s = running()
    s.output_not_finite(1.02, "action is not finite: [nan]")
    assert s.transitions[-1].text == "DAMPING: action is not finite: [nan]"
    s = running()
    s.inference_failed(1.02, "inference error: RuntimeError: boom")
    assert s.transitions[-1].text == "DAMPING: inference error: RuntimeError: boom"
    assert s.counters.faults["inference_error"] == 1


def test_fall():
    s = running(tilt_limit_rad=0.5)
    s.check_inputs(1.02, SensorHealth(1.02, 1.02, tilt_rad=0.6))
    assert s.transitions[-1].text == "DAMPING: tilt 0.600 rad beyond the limit 0.500 rad (fall)"
    assert s.request_start(1.04)[0] is False  # still tilted


def test_spin_watchdog_stops_a_policy_that_keeps_turning_fast():
    s = running()
    t = 1.0
    for _ in range(25):  # above the limit from 1.02 s to 1.50 s (0.48 s): still allowed
        t = round(t + PERIOD, 10)
        s.check_inputs(t, fresh(t, yaw_rate_rad_s=-14.0))
    assert s.state == State.RUNNING
    t = round(t + PERIOD, 10)
    s.check_inputs(t, fresh(t, yaw_rate_rad_s=-14.0))
    assert s.state == State.DAMPING
    assert s.transitions[-1].text == ("DAMPING: yaw rate -14.0 rad/s beyond the limit 8 rad/s "
                                      "for 0.50 s (spinning)")
    assert s.counters.faults["spin"] == 1
    assert s.request_start(t)[0] is True  # not a latched fault: the operator may start again


def test_spin_watchdog_forgives_short_turns_and_can_be_switched_off():
    s = running()
    t = 1.0
    for k in range(100):  # 0.4 s above the limit, then one period below, repeated
        t = round(t + PERIOD, 10)
        s.check_inputs(t, fresh(t, yaw_rate_rad_s=12.0 if k % 21 < 20 else 1.0))
    assert s.state == State.RUNNING and s.counters.faults["spin"] == 0
    off = running(max_yaw_rate_rad_s=0.0)
    t = 1.0
    for _ in range(100):
        t = round(t + PERIOD, 10)
        off.check_inputs(t, fresh(t, yaw_rate_rad_s=30.0))
    assert off.state == State.RUNNING


def test_estop_latches_until_reset():
    s = running()
    s.set_estop(1.02, True)
    assert s.transitions[-1].text == "DAMPING: e-stop"
    s.check_inputs(1.04, fresh(1.04))
    assert s.request_start(1.04) == (False, "refused: e-stop latched (call policy/reset_estop once it is released)")
    assert s.reset_estop(1.05) == (False, "refused: the e-stop input still says stop")
    s.set_estop(1.06, False)
    assert s.request_start(1.06)[0] is False  # releasing the button does not unlatch
    assert s.reset_estop(1.07) == (True, "e-stop reset; state stays DAMPING until policy/start")
    assert s.state == State.DAMPING
    assert s.request_start(1.08) == (True, "STAND_UP: policy/start")
    assert s.counters.faults["estop"] == 1


def test_estop_in_damping_still_latches():
    s = supervisor()
    s.check_inputs(0.0, fresh(0.0))
    s.set_estop(0.0, True)
    s.set_estop(0.0, False)
    assert s.request_start(0.0)[0] is False


def test_fault_during_stand_up():
    s = supervisor()
    s.check_inputs(0.0, fresh(0.0))
    s.request_start(0.0)
    s.check_inputs(0.2, SensorHealth(0.2, 0.2, tilt_rad=2.0))
    assert (s.transitions[-1].previous, s.transitions[-1].state) == (State.STAND_UP, State.DAMPING)


def test_teleop_loss_holds_position_then_stops_in_a_controlled_way():
    s = running(teleop_hold_after_s=0.5, teleop_stop_after_s=2.0, controlled_stop_time_s=1.0)
    assert s.teleop(1.2, 1.0) == (TeleopPhase.ACTIVE, 0.0)
    assert s.teleop(1.6, 1.0) == (TeleopPhase.HOLD, 0.0)
    assert s.teleop(3.5, 1.0) == (TeleopPhase.STOPPING, pytest.approx(0.5))
    assert s.state == State.RUNNING
    s.teleop(4.0, 1.0)
    assert s.state == State.DAMPING
    assert s.transitions[-1].text == "DAMPING: teleop lost for 3.00 s: controlled stop completed"
    assert s.counters.faults["teleop_lost"] == 1


def test_teleop_coming_back_resumes():
    s = running()
    assert s.teleop(2.0, 1.0)[0] == TeleopPhase.HOLD
    assert s.teleop(2.02, 2.01)[0] == TeleopPhase.ACTIVE


def test_start_without_teleop_counts_from_the_start():
    s = running(teleop_hold_after_s=0.5)
    assert s.teleop(1.4, None)[0] == TeleopPhase.ACTIVE  # RUNNING since 1.0
    assert s.teleop(1.6, None)[0] == TeleopPhase.HOLD


def test_shadow_mode_goes_to_shadow_and_faults_still_apply():
    s = supervisor(shadow=True)
    s.check_inputs(0.0, fresh(0.0))
    assert s.request_start(0.0) == (True, "SHADOW: policy/start")
    assert s.policy_active
    s.check_inputs(0.1, SensorHealth(0.0, 0.1, tilt_rad=0.0))
    assert s.transitions[-1].text.startswith("DAMPING: IMU is 100.0 ms old")
