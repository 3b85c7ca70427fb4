"""Process set-up shared by the nodes' ``main()``s. Like ``qos``, this module does not import
rclpy itself; ``init_ros`` does, when a node's main calls it."""
from __future__ import annotations

import signal
import threading


def _leave_sigint_to_rclpy(signum, frame) -> None:
    pass


def init_ros(args: list[str] | None = None) -> None:
    """``rclpy.init`` with SIGINT left to rclpy alone.

    rclpy's own SIGINT handler shuts the context down and then calls the handler that was
    installed before it. Python's default one would also raise KeyboardInterrupt inside
    whatever callback runs at that moment (a policy tick mid-inference, a CAN cycle), which the
    executor logs as FATAL. With a no-op handler under rclpy's, SIGINT ends each node's spin
    loop at its next ``rclpy.ok()`` check and its ``finally`` block (summaries, motor stop
    cycles) runs undisturbed. Signal handlers belong to the main thread: called from another
    thread (an in-process test), only ``rclpy.init`` runs.
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _leave_sigint_to_rclpy)
    import rclpy

    rclpy.init(args=args)
