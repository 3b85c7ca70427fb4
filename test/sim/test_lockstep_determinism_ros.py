"""Lockstep over DDS is deterministic given the seed (sim node in its own process)."""
import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.experimental import EventsExecutor  # noqa: E402

from ascento_core.robot import load_robot  # noqa: E402
from ascento_sim_bridge.client import ControllerClient  # noqa: E402
from ascento_sim_bridge.controllers import BalanceController  # noqa: E402
from ascento_sim_bridge.launch import SimProcess, spin_until  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]

PERIODS = 75  # 1.5 s of sim time


def lockstep_run(seed: int) -> np.ndarray:
    """Every answered period's reading (IMU + joints) of a closed-loop run with pushes and noise."""
    robot = load_robot()
    rows = []
    overrides = ["clock_mode=lockstep", "lockstep_wait_timeout_s=5.0", f"seed={seed}",
                 "pushes.enabled=true",
                 "pushes.interval_min_s=0.3", "pushes.interval_max_s=0.5",
                 "imu.gyro_noise_std_rad_s=0.02", "imu.accel_noise_std_m_s2=0.05"]
    with SimProcess(overrides) as sim:
        rclpy.init()
        try:
            def record(reading, command):
                rows.append(np.concatenate([[reading.stamp_ns], reading.orientation_wxyz,
                                            reading.angular_velocity_rad_s,
                                            reading.joint_position_rad,
                                            reading.joint_velocity_rad_s]))

            client = ControllerClient(robot, BalanceController(robot), lockstep=True,
                                      on_answer=record)
            executor = EventsExecutor()
            executor.add_node(client)
            assert spin_until(executor, lambda: client.answered >= PERIODS, timeout_s=60,
                              sim=sim), sim.log()
            client.destroy_node()
        finally:
            rclpy.try_shutdown()
        sim.stop()
        summary = sim.summary()
    assert summary["lockstep_timeouts"] == 0 and summary["pushes"] >= 2
    return np.array(rows[:PERIODS])


def test_same_seed_gives_the_same_trajectory_in_lockstep():
    first, again, other = lockstep_run(3), lockstep_run(3), lockstep_run(4)
    assert first.shape == (PERIODS, 20)
    np.testing.assert_array_equal(first[:, 0], np.arange(PERIODS) * 20_000_000)
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first[:, 1:], other[:, 1:])


class LossyClient(ControllerClient):
    """Loses the first copy of every 10th period-start joint_states sample, as a best-effort
    topic may (e.g. before the reader has discovered the sim)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.dropped: set[int] = set()

    def _on_joints_raw(self, raw: bytes) -> None:
        from ascento_core.cdr import stamp_ns_of_raw

        stamp = stamp_ns_of_raw(raw)
        if stamp % (10 * self.period_ns) == 5 * self.period_ns and stamp not in self.dropped:
            self.dropped.add(stamp)
            return
        super()._on_joints_raw(raw)


def answered_readings(client_class, periods: int = 40) -> tuple[np.ndarray, dict, int]:
    robot = load_robot()
    rows = []
    with SimProcess(["clock_mode=lockstep", "seed=5", "pushes.enabled=true",
                     "pushes.interval_min_s=0.2", "pushes.interval_max_s=0.3"]) as sim:
        rclpy.init()
        try:
            client = client_class(robot, BalanceController(robot), lockstep=True,
                                  on_answer=lambda reading, command: rows.append(np.concatenate(
                                      [[reading.stamp_ns], reading.joint_position_rad])))
            executor = EventsExecutor()
            executor.add_node(client)
            assert spin_until(executor, lambda: client.answered >= periods, timeout_s=60,
                              sim=sim), sim.log()
            dropped = len(getattr(client, "dropped", ()))
            client.destroy_node()
        finally:
            rclpy.try_shutdown()
        sim.stop()
        summary = sim.summary()
    return np.array(rows[:periods]), summary, dropped


def test_a_lost_sample_is_sent_again_and_the_run_stays_the_same():
    clean, clean_summary, _ = answered_readings(ControllerClient)
    lossy, summary, dropped = answered_readings(LossyClient)
    assert dropped >= 3
    assert summary["lockstep_timeouts"] == 0, summary
    assert summary["lockstep_resends"] >= dropped, summary
    np.testing.assert_array_equal(lossy, clean)
    assert clean_summary["lockstep_timeouts"] == 0
