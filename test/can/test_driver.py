"""The CAN driver against emulated MIT motors on python-can's virtual bus (in-process)."""
import itertools

import can
import numpy as np
import pytest

from ascento_core.config import ConfigError, load_config
from ascento_core.joint_command import JointCommand
from ascento_core.robot import load_robot
from ascento_can.driver import CAN_ERR_BUSOFF, CanMotorDriver
from ascento_can.emulator import EmulatedMotor, MotorBusEmulator
from ascento_can.mit import MOTOR_MODELS
from ascento_can.motor_config import CanConfig, check_against_robot
from ascento_can.node import load_can_config

_channels = itertools.count()


@pytest.fixture
def rig():
    """Driver on two virtual buses, each served by a MotorBusEmulator thread."""
    tag = next(_channels)
    base = load_can_config(None)
    config = load_config(CanConfig, {
        "interface": "virtual", "buses": [f"t{tag}a", f"t{tag}b"], "reply_timeout_s": 0.02,
        "stop_cycles": 2, "max_missed_replies": 3,
        "motors": {joint: {"bus": f"t{tag}a" if m.bus == "can0" else f"t{tag}b", "id": m.id,
                           "model": m.model, "direction": m.direction,
                           "zero_offset_rad": m.zero_offset_rad}
                   for joint, m in base.motors.items()},
    })
    robot = load_robot()
    driver_buses, emulators, emulator_buses = {}, [], []
    for channel in config.buses:
        driver_buses[channel] = can.Bus(interface="virtual", channel=channel, ignore_config=True)
        motor_bus = can.Bus(interface="virtual", channel=channel, ignore_config=True)
        emulator_buses.append(motor_bus)
        motors = [EmulatedMotor(m.id, MOTOR_MODELS[m.model]) for m in config.motors.values()
                  if m.bus == channel]
        emulators.append(MotorBusEmulator(motor_bus, motors, config.host_id).start())
    motors = {m.motor_id: m for e in emulators for m in e.motors.values()}
    now = [0.0]
    driver = CanMotorDriver(config, robot, driver_buses)
    yield driver, motors, config, robot, now
    for e in emulators:
        e.stop()
    for bus in list(driver_buses.values()) + emulator_buses:
        bus.shutdown()


def test_start_enters_motor_mode_and_sends_damping_first(rig):
    driver, motors, config, robot, _ = rig
    driver.start()
    assert all(m.motor_mode for m in motors.values())
    for joint in robot.joints:
        command = motors[config.motors[joint.name].id].last_command
        assert command.kp == 0.0  # damping, not a position hold
        assert command.kd == pytest.approx(joint.damping_kd, abs=5 / 4095)
    assert driver.fault is None and driver.state.fresh.all()


def test_position_command_reaches_motors_in_motor_frame(rig):
    driver, motors, config, robot, _ = rig
    driver.start()
    target = robot.default_position_rad.copy()
    target[4:] = 0.0
    velocity = np.array([0, 0, 0, 0, 5.0, 5.0])
    driver.accept(JointCommand.hold(robot, target, velocity), now_s=0.0)
    driver.cycle(now_s=0.01)
    right_hip = motors[config.motors["right_hip"].id].last_command
    assert config.motors["right_hip"].direction == -1
    assert right_hip.position_rad == pytest.approx(-target[2], abs=26 / 65535)
    assert right_hip.kp == pytest.approx(robot.kp[2], abs=500 / 4095)
    left_wheel = motors[config.motors["left_wheel"].id].last_command
    assert left_wheel.kp == 0.0 and left_wheel.velocity_rad_s == pytest.approx(5.0, abs=0.05)
    right_wheel = motors[config.motors["right_wheel"].id].last_command
    assert right_wheel.velocity_rad_s == pytest.approx(-5.0, abs=0.05)


def test_command_timeout_goes_to_damping(rig):
    driver, motors, config, robot, _ = rig
    driver.start()
    driver.accept(JointCommand.hold(robot), now_s=0.0)
    driver.cycle(now_s=0.05)
    assert motors[config.motors["left_knee"].id].last_command.kp > 0
    driver.cycle(now_s=0.05 + config.command_timeout_s + 0.01)
    assert motors[config.motors["left_knee"].id].last_command.kp == 0.0
    assert driver.counters.commands.timeouts == 1


def test_missed_replies_fault_all_motors_into_damping(rig):
    driver, motors, config, robot, _ = rig
    driver.start()
    driver.accept(JointCommand.hold(robot), now_s=0.0)
    silent = motors[config.motors["left_hip"].id]
    silent.silent = True
    for i in range(config.max_missed_replies):
        driver.cycle(now_s=0.001 * i)
    assert driver.fault is not None and "left_hip" in driver.fault and "missed 3" in driver.fault
    driver.cycle(now_s=0.004)
    assert all(m.last_command.kp == 0.0 for m in motors.values() if m is not silent)
    silent.silent = False
    driver.reset_fault()
    driver.cycle(now_s=0.005)
    assert driver.fault is None
    assert all(m.last_command.kp == 0.0 for m in motors.values())  # still damped until a command


def test_motor_error_code_and_temperature_fault(rig):
    driver, motors, config, robot, _ = rig
    driver.start()
    motors[config.motors["right_knee"].id].error_code = 2
    driver.cycle()
    assert driver.fault == f"right_knee (id {config.motors['right_knee'].id}) reports over_current"
    diagnostics = driver.diagnostics()
    assert diagnostics["right_knee.error"] == "over_current" and diagnostics["faults"] == 1


def test_wheel_position_is_unwrapped_across_the_field_limit(rig):
    driver, motors, config, robot, _ = rig
    driver.start()
    wheel = motors[config.motors["left_wheel"].id]
    index = robot.index("left_wheel")
    readings = []
    for position in np.linspace(10.0, 40.0, 61):  # crosses +12.5 and +37.5 (two wraps)
        wheel.position_rad, wheel.velocity_rad_s = position, 0.0
        driver.cycle()
        readings.append(driver.state.position_rad[index])
    np.testing.assert_allclose(readings, np.linspace(10.0, 40.0, 61), atol=1e-3)


def test_bus_off_error_frame_faults(rig):
    driver, *_ = rig
    driver.start()
    driver._handle(driver.config.buses[0], can.Message(arbitration_id=CAN_ERR_BUSOFF,
                                                       is_error_frame=True), set())
    assert driver.fault == f"bus-off on {driver.config.buses[0]}"


def test_send_failures_fault_after_limit():
    class FullBus(can.BusABC):
        def __init__(self):
            super().__init__(channel="full")

        def send(self, msg, timeout=None):
            raise can.CanOperationError("Transmit buffer full")

        def _recv_internal(self, timeout):
            return None, False

    robot = load_robot()
    config = load_config(CanConfig, {"interface": "virtual", "buses": ["can0", "can1"],
                                     "motors": {j: vars(m) for j, m in load_can_config(None).motors.items()}})
    driver = CanMotorDriver(config, robot, {"can0": FullBus(), "can1": FullBus()})
    driver.cycle()
    assert driver.fault is not None and "sends failed in a row" in driver.fault
    assert driver.counters.send_errors >= config.max_send_errors


@pytest.mark.parametrize("edit, message", [
    (lambda m: m.pop("left_hip"), r"motors: no motor for joint\(s\) \['left_hip'\]"),
    (lambda m: m["left_knee"].update(id=1), "motors.left_knee.id: 1 on can0 is already left_hip"),
    (lambda m: m["left_hip"].update(model="AK80-6"), "motors.left_hip.model: AK80-6 carries 12.0 Nm"),
    (lambda m: m["left_hip"].update(bus="can7"), "motors.left_hip.bus: 'can7' is not in buses"),
    (lambda m: m["left_hip"].update(direction=2), "motors.left_hip.direction: must be one of"),
    (lambda m: m["left_hip"].update(zero_offset_rad=12.0), "motors.left_hip.zero_offset_rad"),
])
def test_bad_motor_map_names_the_key(edit, message):
    motors = {j: dict(vars(m)) for j, m in load_can_config(None).motors.items()}
    edit(motors)
    with pytest.raises(ConfigError, match=message):
        config = load_config(CanConfig, {"motors": motors})
        check_against_robot(config, load_robot())
