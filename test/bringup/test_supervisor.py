"""The supervisor starts children, prefixes their output, stops all of them in rank order when an
essential child exits or on SIGINT, escalates to SIGTERM, and leaves no orphan behind."""
import io
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ascento_bringup.supervisor import ChildSpec, Supervisor, SupervisorSettings

FAST = SupervisorSettings(sigint_timeout_s=3.0, sigterm_timeout_s=2.0, stop_pause_s=0.05,
                          poll_period_s=0.02)

# A child that prints, then waits; on SIGINT it appends its name to a log file and exits 0.
POLITE = textwrap.dedent("""
    import signal, sys, time
    name, log = sys.argv[1], sys.argv[2]
    def stop(*_):
        with open(log, "a") as f:
            f.write(name + "\\n")
        print(name + " got SIGINT", flush=True)
        sys.exit(0)
    signal.signal(signal.SIGINT, stop)
    print(name + " line one", flush=True)
    print(name + " line two", flush=True)
    while True:
        time.sleep(0.01)
""")


def polite(name, log, **kwargs):
    return ChildSpec(name, [sys.executable, "-c", POLITE, name, str(log)], **kwargs)


def exits(name, code, after_s=0.3, **kwargs):
    script = f"import sys, time; print('{name} bye', flush=True); time.sleep({after_s}); sys.exit({code})"
    return ChildSpec(name, [sys.executable, "-c", script], **kwargs)


def test_essential_exit_stops_everything_in_rank_order_with_prefixed_output(tmp_path):
    log = tmp_path / "stops.txt"
    sink = io.StringIO()
    specs = [polite("motors", log, stop_rank=90), polite("policy", log, stop_rank=10),
             polite("teleop", log, stop_rank=20, essential=False),
             exits("monitor", 3, after_s=1.0, stop_rank=20)]
    result = Supervisor(specs, settings=FAST, sink=sink).run(install_signal_handlers=False)
    out = sink.getvalue()
    for name in ("motors", "policy", "teleop"):
        assert f"[{name}] {name} line one\n" in out
        assert f"[{name}] {name} line two\n" in out
        assert f"[{name}] {name} got SIGINT\n" in out
    assert "[monitor] monitor bye\n" in out
    assert "[bringup] monitor exited with code 3: stopping the stack" in out
    # policy first, the operator side next, the motor side last
    assert log.read_text().split() == ["policy", "teleop", "motors"]
    assert result.first_exit == "monitor"
    assert result.returncode == 3
    assert {n: (o.returncode, o.stopped_by) for n, o in result.outcomes.items()} == {
        "motors": (0, "SIGINT"), "policy": (0, "SIGINT"), "teleop": (0, "SIGINT"),
        "monitor": (3, "exited")}


def test_an_essential_child_ending_with_zero_is_still_a_failure_unless_it_is_the_result(tmp_path):
    log = tmp_path / "stops.txt"
    result = Supervisor([polite("sim", log), exits("policy", 0)], settings=FAST,
                        sink=io.StringIO()).run(install_signal_handlers=False)
    assert result.first_exit == "policy" and result.returncode == 1
    result = Supervisor([polite("sim", log), exits("demo", 0, result_source=True)],
                        settings=FAST, sink=io.StringIO()).run(install_signal_handlers=False)
    assert result.returncode == 0


def test_a_non_essential_exit_keeps_the_stack_running(tmp_path):
    log = tmp_path / "stops.txt"
    sink = io.StringIO()
    specs = [polite("sim", log), exits("teleop", 2, after_s=0.0, essential=False),
             exits("demo", 0, after_s=1.5, result_source=True)]
    result = Supervisor(specs, settings=FAST, sink=sink).run(install_signal_handlers=False)
    assert "teleop exited with code 2 (not essential: the rest keeps running)" in sink.getvalue()
    assert result.first_exit == "demo"
    assert result.outcomes["sim"].stopped_by == "SIGINT"
    assert result.returncode == 0


def test_a_child_that_ignores_sigint_gets_sigterm(tmp_path):
    stubborn = ChildSpec("stubborn", [sys.executable, "-c",
                                      "import signal, time\n"
                                      "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
                                      "print('ready', flush=True)\n"
                                      "while True: time.sleep(0.01)"])
    sink = io.StringIO()
    settings = SupervisorSettings(sigint_timeout_s=0.5, sigterm_timeout_s=2.0, stop_pause_s=0.0)
    result = Supervisor([stubborn, exits("demo", 0, after_s=0.8, result_source=True)],
                        settings=settings, sink=sink).run(install_signal_handlers=False)
    assert result.outcomes["stubborn"].stopped_by == "SIGTERM"
    assert result.outcomes["stubborn"].returncode == -signal.SIGTERM
    assert "[bringup] stubborn still running: SIGTERM" in sink.getvalue()


def test_a_missing_program_fails_at_start_not_silently():
    with pytest.raises(FileNotFoundError):
        Supervisor([ChildSpec("ghost", ["/nonexistent/ascento-ghost"])], settings=FAST,
                   sink=io.StringIO()).run(install_signal_handlers=False)


def test_duplicate_names_are_refused():
    with pytest.raises(ValueError, match="unique"):
        Supervisor([exits("a", 0), exits("a", 0)])


SUPERVISOR_SCRIPT = textwrap.dedent("""
    import sys
    from ascento_bringup.supervisor import ChildSpec, Supervisor, SupervisorSettings
    polite, log = sys.argv[1], sys.argv[2]
    children = [ChildSpec("motors", [sys.executable, "-c", polite, "motors", log], stop_rank=90),
                ChildSpec("policy", [sys.executable, "-c", polite, "policy", log], stop_rank=10)]
    settings = SupervisorSettings(sigint_timeout_s=3.0, sigterm_timeout_s=2.0, stop_pause_s=0.05)
    sys.exit(Supervisor(children, settings=settings).run().returncode)
""")


def _start_supervisor(tmp_path):
    log = tmp_path / "stops.txt"
    process = subprocess.Popen([sys.executable, "-c", SUPERVISOR_SCRIPT, POLITE, str(log)],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    deadline = time.monotonic() + 20.0
    while not all(any(line.startswith(f"[{name}] {name} line two") for line in lines)
                  for name in ("motors", "policy")):
        assert time.monotonic() < deadline, "children did not start:\n" + "".join(lines)
        lines.append(process.stdout.readline())
    return process, log, lines


def _child_pids(lines):
    return [int(line.split("(pid ")[1].split(",")[0].split(")")[0]) for line in lines
            if "started" in line and "(pid " in line]


def test_sigint_to_the_supervisor_stops_all_cleanly_in_order(tmp_path):
    process, log, lines = _start_supervisor(tmp_path)
    pids = _child_pids(lines)
    assert len(pids) == 2
    # Children run in their own process groups: a terminal's Ctrl-C reaches only the supervisor,
    # which stops them in order.
    assert all(os.getpgid(pid) == pid != os.getpgid(process.pid) for pid in pids)
    process.send_signal(signal.SIGINT)
    out, _ = process.communicate(timeout=20)
    assert process.returncode == 0, "".join(lines) + out
    assert "[bringup] stopping: SIGINT received" in out
    assert log.read_text().split() == ["policy", "motors"]
    assert "motors 0 (SIGINT), policy 0 (SIGINT); exit code 0" in out


def test_children_die_with_a_killed_supervisor(tmp_path):
    process, _, lines = _start_supervisor(tmp_path)
    pids = _child_pids(lines)
    process.kill()
    process.wait(timeout=10)
    deadline = time.monotonic() + 10.0
    alive = pids
    while alive and time.monotonic() < deadline:
        alive = [pid for pid in alive if Path(f"/proc/{pid}").exists()
                 and Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"]
        time.sleep(0.05)
    assert not alive, f"orphaned children {alive}"


def test_a_requested_stop_is_clean_only_if_every_child_ended_well(tmp_path):
    import threading

    log = tmp_path / "stops.txt"
    for teleop_code, expected in ((0, 0), (2, 1)):
        supervisor = Supervisor([polite("sim", log), exits("teleop", teleop_code, after_s=0.0,
                                                           essential=False)],
                                settings=FAST, sink=io.StringIO())
        threading.Timer(1.5, supervisor.request_stop, ["operator asked"]).start()
        result = supervisor.run(install_signal_handlers=False)
        assert result.reason == "operator asked" and result.first_exit is None
        assert result.outcomes["sim"].stopped_by == "SIGINT"
        assert result.returncode == expected


def test_start_after_waits_for_the_ready_line_and_gives_up_when_it_never_comes(tmp_path):
    log = tmp_path / "stops.txt"
    slow = ChildSpec("operator", [sys.executable, "-c",
                                  "import time\ntime.sleep(0.8)\nprint('operator ready', flush=True)\n"
                                  "time.sleep(60)"], ready_text="operator ready")
    sink = io.StringIO()
    specs = [slow, polite("sim", log, start_after="operator"),
             exits("demo", 0, after_s=0.5, result_source=True)]
    Supervisor(specs, settings=FAST, sink=sink).run(install_signal_handlers=False)
    out = sink.getvalue()
    assert out.index("[operator] operator ready") < out.index("[bringup] started sim")

    quitter = ChildSpec("operator", [sys.executable, "-c", "import sys; sys.exit(4)"],
                        ready_text="operator ready")
    sink = io.StringIO()
    result = Supervisor([quitter, polite("sim", log, start_after="operator")], settings=FAST,
                        sink=sink).run(install_signal_handlers=False)
    assert result.reason == "operator exited (4) before it was ready"
    assert result.outcomes["sim"].stopped_by == "not started"
    assert result.returncode == 1

    with pytest.raises(ValueError, match="start_after"):
        Supervisor([polite("sim", log, start_after="operator"), slow])
