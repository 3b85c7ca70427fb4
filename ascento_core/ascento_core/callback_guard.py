"""How a node process stops on SIGINT/SIGTERM: a flag, checked by the node's loops.

rclpy's own signal handler shuts the context down from a thread of its own, and Python's default
handler raises ``KeyboardInterrupt`` in the main thread, inside whatever callback the executor
runs at that moment (a lockstep policy tick mid-inference, a sim command). The executor logs
that as FATAL "Exception in 'subscriptions' callback", and a callback whose publish races the
context's shutdown raises ``RCLError``, turning a clean stop into exit code 1. Neither is a
fault of the node, and both scare the person who pressed Ctrl-C. Catching the interrupt inside
each callback is not enough: Python delivers it at any bytecode, also at the wrapper's entry
(seen in 1 of 10 demo runs).

So the node mains call ``init_ros``: rclpy without its signal handlers, and a Python handler
whose first SIGINT or SIGTERM only sets a process-wide flag (``stop_signal_received``). Nothing
is raised and the context stays up; every spin loop checks the flag (through
``CallbackGuard.stop_requested``), ends at its next turn, and its ``finally`` block (summaries,
motor stop cycles, ``rclpy.try_shutdown``) runs on a working context. A second signal raises
``KeyboardInterrupt`` as Python would, so a node that hangs can still be forced.

``CallbackGuard`` is the second line: a ``KeyboardInterrupt`` inside a callback (a second
Ctrl-C, or a process that did not use ``init_ros``), or any exception raised after the context
went down, ends that callback, sets ``stop_requested`` and is counted. Any exception while the
context is up is re-raised unchanged: real errors stay loud. ``GuardedCallbacks`` is the mixin
for rclpy ``Node`` subclasses: every subscription, timer and service callback the node creates
goes through its guard. Only ``init_ros`` imports rclpy (when called), so the rest is tested in
plain pytest.
"""
from __future__ import annotations

import functools
import signal
import threading
from typing import Any, Callable

_stop_signal = threading.Event()
_stop_signal_name: list[str] = []


def stop_signal_received() -> bool:
    """True once this process got SIGINT or SIGTERM through ``install_stop_signals``."""
    return _stop_signal.is_set()


def stop_signal_name() -> str | None:
    return _stop_signal_name[0] if _stop_signal_name else None


def _on_stop_signal(signum, frame) -> None:
    if _stop_signal.is_set():
        raise KeyboardInterrupt  # the second signal: force it, as Python's default would
    _stop_signal_name.append(signal.Signals(signum).name)
    _stop_signal.set()


def install_stop_signals() -> bool:
    """SIGINT and SIGTERM set the stop flag (main thread only; returns whether installed)."""
    if threading.current_thread() is not threading.main_thread():
        return False
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _on_stop_signal)
    return True


def init_ros(args: list[str] | None = None) -> None:
    """``rclpy.init`` for a node process: rclpy's signal handlers left out, the stop flag's
    installed instead (see the module docstring). Off the main thread (an in-process test),
    plain ``rclpy.init``."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    if threading.current_thread() is threading.main_thread():
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        install_stop_signals()
    else:
        rclpy.init(args=args)


class StopRequested(Exception):
    """Raised by a node's own loop to unwind once ``stop_requested`` is set; ``call`` ends it
    quietly without counting it again."""


class CallbackGuard:
    def __init__(self, context_ok: Callable[[], bool]):
        self._context_ok = context_ok
        self._stop_requested = False
        self.interrupted_callbacks = 0  # KeyboardInterrupt raised inside a callback
        self.errors_after_shutdown = 0  # exceptions raised after the context went down
        self.last_error_after_shutdown: str | None = None

    @property
    def stop_requested(self) -> bool:
        """A callback met a stop, or the process got its stop signal."""
        return self._stop_requested or _stop_signal.is_set()

    def _swallow(self, error: BaseException) -> bool:
        if isinstance(error, StopRequested):
            self._stop_requested = True
            return True
        if isinstance(error, KeyboardInterrupt):
            self.interrupted_callbacks += 1
            self._stop_requested = True
            return True
        if isinstance(error, Exception) and not self._context_ok():
            self.errors_after_shutdown += 1
            self.last_error_after_shutdown = f"{type(error).__name__}: {error}"
            self._stop_requested = True
            return True
        return False

    def call(self, function: Callable[..., Any], *args, **kwargs) -> Any:
        """Run ``function`` (an ``executor.spin_once``) under the same rule: rclpy's
        EventsExecutor raises RuntimeError from ``spin_once`` when the context is shut down
        inside it, which is the stop itself, not an error."""
        try:
            return function(*args, **kwargs)
        except BaseException as error:
            if not self._swallow(error):
                raise
            return None

    def wrap(self, callback: Callable[..., Any]) -> Callable[..., Any]:
        """A subscription or timer callback; returns None when an interrupt ended it."""
        @functools.wraps(callback)
        def guarded(*args):
            try:
                return callback(*args)
            except BaseException as error:
                if not self._swallow(error):
                    raise
                return None
        return guarded

    def wrap_service(self, callback: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
        """A service callback ``(request, response) -> response``; an interrupted one answers
        the response as it stands (the executor must send a response object)."""
        @functools.wraps(callback)
        def guarded(request, response):
            try:
                return callback(request, response)
            except BaseException as error:
                if not self._swallow(error):
                    raise
                return response
        return guarded

    def summary(self) -> dict:
        """The fields the nodes' summary lines carry."""
        return {"stop_requested": self.stop_requested, "stop_signal": stop_signal_name(),
                "interrupted_callbacks": self.interrupted_callbacks,
                "errors_after_shutdown": self.errors_after_shutdown}


class GuardedCallbacks:
    """Mixin placed before ``rclpy.node.Node``: ``class PolicyNode(GuardedCallbacks, Node)``.

    ``self.callback_guard`` is created on first use, from the node's own context, so the mixin
    needs no constructor of its own.
    """

    @property
    def callback_guard(self) -> CallbackGuard:
        guard = self.__dict__.get("_callback_guard")
        if guard is None:
            context = self.context
            guard = self.__dict__["_callback_guard"] = CallbackGuard(context.ok)
        return guard

    def create_subscription(self, msg_type, topic, callback, *args, **kwargs):
        return super().create_subscription(msg_type, topic, self.callback_guard.wrap(callback),
                                           *args, **kwargs)

    def create_timer(self, timer_period_sec, callback, *args, **kwargs):
        return super().create_timer(timer_period_sec, self.callback_guard.wrap(callback),
                                    *args, **kwargs)

    def create_service(self, srv_type, srv_name, callback, *args, **kwargs):
        return super().create_service(srv_type, srv_name, self.callback_guard.wrap_service(callback),
                                      *args, **kwargs)
