"""CAN motor stack for Ascento (MIT-mode servos over SocketCAN, via python-can).

Pure core (no rclpy): ``mit`` (frame codec), ``motor_config`` (validated motor map), ``driver``
(cycle, watchdog, faults), ``emulator`` (a MIT-mode motor that answers on a bus, for tests and
bench set-ups). ``node`` is the thin ROS wrapper.
"""
