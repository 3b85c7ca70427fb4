"""Start, watch and stop the stack's processes: the project's small equivalent of ros2 launch.

Pure Python (no rclpy). Every child runs in its own process group, so a Ctrl-C in the terminal
reaches only the supervisor, which then stops the children **in order** (lowest ``stop_rank``
first: the policy before the motor side, so the motors see the command timeout and damp
instead of dying under a running controller). Each child is asked with SIGINT (rclpy's clean
shutdown path), then SIGTERM, then SIGKILL, each after its timeout. Children also get SIGTERM
from the kernel if the supervisor itself dies (PR_SET_PDEATHSIG), so none is left orphaned.

Every output line of a child is written to the sink as ``[name] line``.
"""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import TextIO

_PR_SET_PDEATHSIG = 1
try:
    _prctl = ctypes.CDLL(None, use_errno=True).prctl  # resolved here: the forked child only calls it
except (OSError, AttributeError):  # not Linux: no parent-death signal, the ordered stop remains
    _prctl = None


def _child_preexec() -> None:
    if _prctl is not None:
        _prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


@dataclass
class ChildSpec:
    """One process of the stack."""

    name: str
    argv: list[str]
    essential: bool = True          # its exit (any code) stops the whole stack
    stop_rank: int = 50             # stop order: lower first (policy 10 ... motor side 90)
    env: dict[str, str] = field(default_factory=dict)   # added to the supervisor's environment
    result_source: bool = False     # its exit code is the stack's exit code (e.g. the demo monitor)
    ready_text: str | None = None   # it is ready once it prints a line containing this
    start_after: str | None = None  # start only once the named (earlier) child is ready
    start_timeout_s: float = 60.0   # ... within this long, else the stack stops


@dataclass
class SupervisorSettings:
    sigint_timeout_s: float = 5.0   # SIGINT -> wait this long -> SIGTERM
    sigterm_timeout_s: float = 3.0  # SIGTERM -> wait this long -> SIGKILL
    stop_pause_s: float = 0.3       # between stopping one rank and the next (command timeout)
    poll_period_s: float = 0.05


@dataclass
class ChildOutcome:
    name: str
    returncode: int | None
    stopped_by: str                 # "exited" (on its own), "SIGINT", "SIGTERM", "SIGKILL", "not started"


@dataclass
class SupervisorResult:
    reason: str                     # why the stack stopped
    first_exit: str | None          # name of the essential child whose exit stopped the stack
    outcomes: dict[str, ChildOutcome]
    returncode: int


class _Child:
    def __init__(self, spec: ChildSpec):
        self.spec = spec
        self.process: subprocess.Popen | None = None
        self.reader: threading.Thread | None = None
        self.stopped_by = "exited"
        self.reported = False
        self.ready = threading.Event()


class Supervisor:
    """Runs ``specs`` until an essential child exits or a stop is requested (SIGINT/SIGTERM to
    the supervisor, or ``request_stop``), then stops every child in ``stop_rank`` order."""

    def __init__(self, specs: list[ChildSpec], *, settings: SupervisorSettings | None = None,
                 sink: TextIO | None = None, name: str = "bringup"):
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise ValueError(f"child names must be unique, got {names}")
        if sum(s.result_source for s in specs) > 1:
            raise ValueError("at most one child can be the result source")
        for index, spec in enumerate(specs):
            if spec.start_after is None:
                continue
            earlier = {s.name: s for s in specs[:index]}
            if spec.start_after not in earlier or earlier[spec.start_after].ready_text is None:
                raise ValueError(f"{spec.name}: start_after={spec.start_after!r} must name an "
                                 "earlier child with a ready_text")
        self.settings = settings or SupervisorSettings()
        self.sink = sink if sink is not None else sys.stdout
        self.name = name
        self._children = [_Child(s) for s in specs]
        self._write_lock = threading.Lock()
        self._stop_reason: str | None = None

    # ---- output ---------------------------------------------------------------------------

    def say(self, text: str) -> None:
        self._write(f"[{self.name}] {text}\n")

    def _write(self, text: str) -> None:
        with self._write_lock:
            self.sink.write(text)
            self.sink.flush()

    def _pump(self, child: _Child) -> None:
        prefix = f"[{child.spec.name}] "
        ready_text = child.spec.ready_text
        for line in child.process.stdout:
            self._write(prefix + line.rstrip("\n") + "\n")
            if ready_text is not None and ready_text in line:
                child.ready.set()

    # ---- control --------------------------------------------------------------------------

    def request_stop(self, reason: str) -> None:
        """Ask the run loop to stop everything (thread- and signal-safe)."""
        if self._stop_reason is None:
            self._stop_reason = reason

    def _start(self, child: _Child) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1", **child.spec.env}
        child.process = subprocess.Popen(
            child.spec.argv, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, errors="replace", bufsize=1,
            process_group=0, preexec_fn=_child_preexec)
        child.reader = threading.Thread(target=self._pump, args=(child,), daemon=True,
                                        name=f"output of {child.spec.name}")
        child.reader.start()
        argv = child.spec.argv[1:] if child.spec.argv[0] == sys.executable else child.spec.argv
        command = " ".join(argv).replace("\n", "\\n")
        self.say(f"started {child.spec.name} (pid {child.process.pid}"
                 f"{', essential' if child.spec.essential else ''}): {command}")

    def run(self, *, install_signal_handlers: bool = True) -> SupervisorResult:
        previous = {}
        if install_signal_handlers:
            def on_signal(signum, _frame):
                self.request_stop(f"{signal.Signals(signum).name} received")
            for signum in (signal.SIGINT, signal.SIGTERM):
                previous[signum] = signal.signal(signum, on_signal)
        first_exit = None
        try:
            for child in self._children:
                if child.spec.start_after is not None:
                    self._wait_ready(child)
                if self._stop_reason is not None:
                    break
                try:
                    self._start(child)
                except OSError as error:
                    # The ones already running must not outlive a failed start.
                    self.say(f"cannot start {child.spec.name}: {error}; stopping the others")
                    self._stop_all()
                    raise
            while self._stop_reason is None:
                for child in self._children:
                    if child.process is None or child.reported:
                        continue
                    code = child.process.poll()
                    if code is None:
                        continue
                    child.reported = True
                    child.reader.join(timeout=1.0)
                    if child.spec.essential:
                        self.say(f"{child.spec.name} exited with code {code}: stopping the stack")
                        first_exit = child.spec.name
                        self.request_stop(f"{child.spec.name} exited ({code})")
                        break
                    self.say(f"{child.spec.name} exited with code {code} (not essential: the "
                             "rest keeps running)")
                else:
                    time.sleep(self.settings.poll_period_s)
            self.say(f"stopping: {self._stop_reason}")
            self._stop_all()
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
        outcomes = {}
        for child in self._children:
            code = None if child.process is None else child.process.returncode
            outcomes[child.spec.name] = ChildOutcome(
                child.spec.name, code, "not started" if child.process is None else child.stopped_by)
        result = SupervisorResult(self._stop_reason, first_exit, outcomes,
                                  self._returncode(first_exit, outcomes))
        self.say("stopped: " + ", ".join(
            f"{o.name} {o.returncode} ({o.stopped_by})" for o in outcomes.values())
            + f"; exit code {result.returncode}")
        return result

    def _wait_ready(self, child: _Child) -> None:
        """Wait until the child that ``child`` starts after is ready; stop on its exit, on a
        stop request or on the timeout."""
        other = next(c for c in self._children if c.spec.name == child.spec.start_after)
        deadline = time.monotonic() + child.spec.start_timeout_s
        while not other.ready.wait(self.settings.poll_period_s):
            if self._stop_reason is not None:
                return
            if other.process.poll() is not None:
                code = other.process.returncode
                self.request_stop(f"{other.spec.name} exited ({code}) before it was ready")
                return
            if time.monotonic() > deadline:
                self.request_stop(f"{other.spec.name} not ready ('{other.spec.ready_text}') "
                                  f"within {child.spec.start_timeout_s} s: {child.spec.name} "
                                  "not started")
                return

    def _returncode(self, first_exit: str | None, outcomes: dict[str, ChildOutcome]) -> int:
        source = next((c.spec.name for c in self._children if c.spec.result_source), None)
        if source is not None:
            outcome = outcomes[source]
            # The result source must have finished on its own: stopped early, there is no result.
            if outcome.stopped_by != "exited" or outcome.returncode is None:
                return 1
            return outcome.returncode
        if first_exit is not None:
            code = outcomes[first_exit].returncode
            return code if code else 1  # an essential child that quits stops the robot: not a success
        # Stopped on request: clean when every child ended well, on its own or on the polite
        # signal (a non-essential child that failed earlier makes the run not clean).
        def clean(o: ChildOutcome) -> bool:
            if o.stopped_by == "not started":
                return True
            if o.stopped_by == "SIGINT":
                return o.returncode in (0, -signal.SIGINT, 128 + signal.SIGINT)
            return o.stopped_by == "exited" and o.returncode == 0
        return 0 if all(clean(o) for o in outcomes.values()) else 1

    def _stop_all(self) -> None:
        ranks = sorted({c.spec.stop_rank for c in self._children})
        for index, rank in enumerate(ranks):
            group = [c for c in self._children if c.spec.stop_rank == rank and c.process is not None
                     and c.process.poll() is None]
            self._stop_group(group)
            if group and index + 1 < len(ranks):
                time.sleep(self.settings.stop_pause_s)
        for child in self._children:
            if child.reader is not None:
                child.reader.join(timeout=2.0)

    def _stop_group(self, group: list[_Child]) -> None:
        s = self.settings
        for signum, timeout_s in ((signal.SIGINT, s.sigint_timeout_s),
                                  (signal.SIGTERM, s.sigterm_timeout_s),
                                  (signal.SIGKILL, s.sigterm_timeout_s)):
            alive = [c for c in group if c.process.poll() is None]
            if not alive:
                return
            for child in alive:
                child.stopped_by = signal.Signals(signum).name
                if signum != signal.SIGINT:
                    self.say(f"{child.spec.name} still running: {child.stopped_by}")
                try:
                    os.killpg(child.process.pid, signum)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + timeout_s
            for child in alive:
                try:
                    child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass

