"""ROS 2 wrapper of the CAN motor driver: joint_commands in, joint_states + diagnostics out.

The CAN cycle runs in its own thread on absolute deadlines (``cycle_rate_hz``); the executor
thread only parses commands. Any exception inside a cycle latches a fault, so the following
cycles send damping; shutdown always sends the stop cycles and exits motor mode.
"""
from __future__ import annotations

import argparse
import sys
import threading
import time

from ascento_core.callback_guard import init_ros, stop_signal_received
from ascento_core.config import ConfigError, load_config_file
from ascento_core.paths import config_file
from ascento_core.robot import load_robot
from ascento_can.motor_config import CanConfig, check_against_robot


def load_can_config(path: str | None, overrides: dict | None = None) -> CanConfig:
    source = path or config_file("ascento_can", "can.yaml")
    return load_config_file(CanConfig, source, section="can", overrides=overrides)


def run_driver(args) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.executors import ExternalShutdownException
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    from ascento_core.joint_command import CommandRejected, parse_joint_command
    from ascento_can.driver import CanMotorDriver, open_buses

    overrides = {"interface": args.interface} if args.interface else {}
    try:
        config = load_can_config(args.config, overrides)
        robot = load_robot()
        check_against_robot(config, robot)
    except ConfigError as error:
        print(f"ascento can: bad configuration: {error}", file=sys.stderr)
        return 2
    from ascento_core.qos import rclpy_profile

    sensor_qos, command_qos = rclpy_profile("sensor"), rclpy_profile("command")
    init_ros()
    node = rclpy.create_node("ascento_can_driver")
    log = node.get_logger()
    buses = open_buses(config)
    driver = CanMotorDriver(config, robot, buses)
    lock = threading.Lock()
    state_pub = node.create_publisher(JointState, "joint_states", sensor_qos)
    diag_pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)

    def on_command(msg: JointState) -> None:
        try:
            command = parse_joint_command(msg.name, msg.position, msg.velocity, msg.effort, robot)
        except CommandRejected as error:
            driver.counters.commands.reject(error)
            log.warning(f"joint_commands rejected: {error}", throttle_duration_sec=1.0)
            return
        with lock:
            driver.accept(command, time.monotonic())

    def on_reset(_request, response):
        with lock:
            previous = driver.fault
            driver.reset_fault()
        response.success = True
        response.message = f"fault cleared ({previous or 'none'}); damping until the next command"
        log.warning(response.message)
        return response

    def publish_diagnostics() -> None:
        with lock:
            values = driver.diagnostics()
        status = DiagnosticStatus(name="ascento_can: motors", hardware_id=",".join(config.buses))
        status.level = DiagnosticStatus.ERROR if values["fault"] else DiagnosticStatus.OK
        status.message = values["fault"] or ("damping" if values["in_damping"] else "commanding")
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = node.get_clock().now().to_msg()
        diag_pub.publish(array)

    node.create_subscription(JointState, "joint_commands", on_command, command_qos)
    node.create_service(Trigger, "can/reset_fault", on_reset)
    node.create_timer(1.0, publish_diagnostics)
    stop = threading.Event()

    def cycle_loop() -> None:
        period = 1.0 / config.cycle_rate_hz
        deadline = time.monotonic()
        reported_fault = None
        while not stop.is_set():
            deadline += period
            with lock:
                try:
                    snapshot = driver.cycle()
                except Exception as error:  # noqa: BLE001 - any fault must end in damping
                    driver._set_fault(f"exception in CAN cycle: {error!r}")
                    snapshot = driver.state
                fault = driver.fault
            if fault != reported_fault:
                (log.error if fault else log.info)(f"CAN fault: {fault}" if fault else "CAN fault cleared")
                reported_fault = fault
            msg = JointState()
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.name = list(robot.joint_names)
            msg.position = snapshot.position_rad.tolist()
            msg.velocity = snapshot.velocity_rad_s.tolist()
            msg.effort = snapshot.effort_nm.tolist()
            if not rclpy.ok() or stop_signal_received():
                break  # Ctrl-C or ROS shut down: the finally block still sends the stop cycles
            try:
                state_pub.publish(msg)
            except Exception as error:  # noqa: BLE001 - shutdown races end the loop, not the stop
                if rclpy.ok():
                    log.error(f"joint_states publish failed: {error!r}")
                break
            slack = deadline - time.monotonic()
            if slack > 0:
                time.sleep(slack)
            elif slack < -period:
                deadline = time.monotonic()  # skipped cycles: resynchronise, do not burst

    with lock:
        driver.start()
    log.info(f"motors in damping on {config.buses} ({config.interface}); waiting for joint_commands")
    thread = threading.Thread(target=cycle_loop, daemon=True)
    thread.start()
    try:
        while rclpy.ok() and not stop_signal_received():
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop.set()
        thread.join(timeout=1.0)
        with lock:
            driver.stop()
        print(f"ascento can: motors stopped: {config.stop_cycles} damping cycles sent, motor mode "
              f"exited ({driver.diagnostics()['fault'] or 'no fault'})", file=sys.stderr, flush=True)
        for bus in buses.values():
            bus.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def run_emulator(args) -> int:
    """Emulated motors for every joint of the config, on its buses (bench and HIL set-ups)."""
    from ascento_can.driver import open_buses
    from ascento_can.emulator import EmulatedMotor, MotorBusEmulator
    from ascento_can.mit import MOTOR_MODELS

    overrides = {"interface": args.interface} if args.interface else {}
    try:
        config = load_can_config(args.config, overrides)
    except ConfigError as error:
        print(f"ascento can: bad configuration: {error}", file=sys.stderr)
        return 2
    buses = open_buses(config)
    emulators = []
    for channel, bus in buses.items():
        motors = [EmulatedMotor(m.id, MOTOR_MODELS[m.model]) for m in config.motors.values()
                  if m.bus == channel]
        emulators.append(MotorBusEmulator(bus, motors, config.host_id).start())
    print(f"emulating {sum(len(e.motors) for e in emulators)} motors on {config.buses} "
          f"({config.interface}); Ctrl-C stops", flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        for emulator in emulators:
            emulator.stop()
        for bus in buses.values():
            bus.shutdown()
    return 0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "can", help="CAN motor driver node and motor emulator (MIT mode, python-can)",
        description="'drive' runs the motor driver node (joint_commands -> MIT frames -> "
        "joint_states); 'emulate' answers on the buses like the motors' firmware.")
    sub = parser.add_subparsers(dest="can_command", metavar="ACTION", required=True)
    for name, func, text in (("drive", run_driver, "run the CAN motor driver node"),
                             ("emulate", run_emulator, "emulate the configured motors on the buses")):
        action = sub.add_parser(name, help=text)
        action.add_argument("--config", help="CAN YAML (default: the package's config/can.yaml)")
        action.add_argument("--interface", help="override the python-can interface "
                            "(socketcan, virtual, udp_multicast)")
        action.set_defaults(func=func)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="can_driver_node")
    parser.add_argument("--config")
    parser.add_argument("--interface")
    args, _ = parser.parse_known_args(argv)
    return run_driver(args)


if __name__ == "__main__":
    sys.exit(main())
