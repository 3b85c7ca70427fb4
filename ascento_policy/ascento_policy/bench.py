"""``ascento bench policy``: the policy node against the sim node in realtime mode.

The sim node runs as its own process (``python -m ascento_sim_bridge.node``, realtime clock); the
policy node runs here with its realtime loop thread, a teleop heartbeat (goal_pose at 20 Hz)
and ``auto_start``. After a warm-up the loop statistics are reset and collected for
``--seconds``. compute = observation + inference + publish of one tick; bare inference = the
network call alone, same ticks; period error = wake-up minus absolute deadline;
sensor-to-command = command publish (wall) minus the stamp of the joint sample it used (the sim
stamps realtime samples with wall time), so it includes the sample's age (sensors at 250 Hz).
"""
from __future__ import annotations

import json
import os
import random
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ascento_policy.stall_probe import parse_probe_output

DEFAULT_HIDDEN = (256, 128, 64)  # ascento_train/config/train.yaml actor_hidden_dims
WARMUP_S = 3.0
FAULT_LOOKBACK_NS = 100_000_000  # a stale-sensor fault: the stall began up to ~100 ms before


def make_actor(folder: Path, hidden=DEFAULT_HIDDEN, seed: int = 0, kind: str = "onnx") -> Path:
    """An MLP of the training actor's shape (TorchScript or ONNX) with a metadata.json."""
    import torch

    from ascento_core.contract import contract_for_robot
    from ascento_core.robot import load_robot

    torch.manual_seed(seed)
    layers, width = [], 27
    for h in hidden:
        layers += [torch.nn.Linear(width, h), torch.nn.ELU()]
        width = h
    net = torch.nn.Sequential(*layers, torch.nn.Linear(width, 6)).eval()
    with torch.no_grad():
        for p in net.parameters():
            p.mul_(0.1)  # small actions: the robot is commanded near its default pose
    if kind == "onnx":
        import warnings

        path = folder / "policy.onnx"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(net, (torch.zeros(1, 27),), str(path), input_names=["obs"],
                              output_names=["actions"], dynamo=False)
    else:
        path = folder / "policy.pt"
        torch.jit.script(net).save(str(path))
    contract = contract_for_robot(load_robot(), action_scale_position_rad=0.5,
                                  action_scale_velocity_rad_s=10.0, action_clip=5.0,
                                  control_period_s=0.02)
    contract.training = {"note": "untrained benchmark actor", "hidden": list(hidden)}
    contract.save(folder / "metadata.json")
    return path


def cpu_steal_s(stat_path: str = "/proc/stat") -> float | None:
    """Time the hypervisor ran something else while this machine's CPUs wanted to run (all
    CPUs, /proc/stat), s; None where the kernel does not report it."""
    try:
        with open(stat_path) as stat:
            fields = stat.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


# Kernel threads that reclaim, compact or monitor memory: their work can stall every process
# (TLB shootdowns, page locks). Found here: a DAMON "pageout" scheme on the development VM.
MEMORY_THREAD_PREFIXES = ("kdamond", "kswapd", "kcompactd", "khugepaged")


def memory_management_threads(proc: str = "/proc") -> dict[str, int]:
    """``{comm: pid}`` of the kernel's memory-management threads (children of kthreadd)."""
    found = {}
    for entry in Path(proc).iterdir():
        if not entry.name.isdigit():
            continue
        try:
            comm = (entry / "comm").read_text().strip()
        except OSError:
            continue
        if comm.startswith(MEMORY_THREAD_PREFIXES):
            found[comm] = int(entry.name)
    return found


def thread_cpu_s(pid: int, proc: str = "/proc") -> float | None:
    """utime + stime of a process or thread, s (None once it is gone)."""
    try:
        fields = Path(proc, str(pid), "stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


class MachineSampler:
    """Samples cumulative machine counters every ``period_s`` in a thread of ordinary priority
    (the loop's SCHED_FIFO is not inherited): ``cpu_steal`` (the hypervisor ran something else
    while this VM wanted to run) and the CPU time of each memory-management kernel thread, so
    that each late wake-up of the loop can be matched with what the machine did around it
    (:func:`attribute_late_wakeups`). The kernel counts both in clock ticks (10 ms).
    """

    def __init__(self, period_s: float = 0.02, read=None):
        import threading

        self.period_s = period_s
        if read is None:
            threads = memory_management_threads()

            def read():
                values = {"cpu_steal": cpu_steal_s()}
                values.update({name: thread_cpu_s(pid) for name, pid in threads.items()})
                return {k: v for k, v in values.items() if v is not None}
        self._read = read
        self.times_ns: list[int] = []
        self.values: dict[str, list[float]] = {}
        self.skipped_samples = 0  # a counter went away mid-run (its thread ended)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="machine-sampler", daemon=True)

    def start(self) -> "MachineSampler":
        first = self._read()
        self.values = {name: [] for name in first}
        if first:
            self._thread.start()
        return self

    def _run(self) -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except (PermissionError, OSError):
            pass  # already an ordinary thread
        while not self._stop.wait(self.period_s):
            sample = self._read()
            if set(sample) != set(self.values):
                self.skipped_samples += 1  # keeps the series aligned; reported by the bench
                continue
            self.times_ns.append(time.monotonic_ns())
            for name, value in sample.items():
                self.values[name].append(value)

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(1.0)


def delta_ms_between(times_ns, values_s, start_ns: int, end_ns: int) -> float | None:
    """How much a cumulative counter grew from the last sample before ``start_ns`` to the first
    one after ``end_ns`` (ms), or None without two samples."""
    import numpy as np

    times = np.asarray(times_ns, dtype=np.int64)
    if times.size < 2:
        return None
    lo = max(int(np.searchsorted(times, start_ns, side="left")) - 1, 0)
    hi = min(max(int(np.searchsorted(times, end_ns, side="right")), lo + 1), times.size - 1)
    return round(float(values_s[hi] - values_s[lo]) * 1e3, 1)


def probe_gap_ms_overlapping(probe_gaps, start_ns: int, end_ns: int,
                             slack_ns: int = 5_000_000) -> float:
    """The longest stall probe gap (``(end_ns, gap_ns)``) that overlaps [start, end] within
    ``slack_ns``, ms; 0 if none."""
    longest = 0
    for gap_end_ns, gap_ns in probe_gaps:
        if gap_end_ns - gap_ns <= end_ns + slack_ns and gap_end_ns >= start_ns - slack_ns:
            longest = max(longest, gap_ns)
    return round(longest / 1e6, 1)


def machine_activity(times_ns, counters: dict, probe_gaps, counter_window: tuple[int, int],
                     probe_interval: tuple[int, int]) -> dict:
    """What the machine did around one event: ``steal_ms`` and ``kernel_ms`` (the threads that
    ran) over ``counter_window``, ``probe_gap_ms`` (the longest stall probe gap overlapping
    ``probe_interval``)."""
    grew = {name: delta_ms_between(times_ns, values, *counter_window)
            for name, values in counters.items()}
    return {"steal_ms": grew.pop("cpu_steal", None),
            "probe_gap_ms": probe_gap_ms_overlapping(probe_gaps, *probe_interval),
            "kernel_ms": {k: v for k, v in grew.items() if v}}


def attribute_late_wakeups(late_wakeups, since_ns: int, times_ns, counters: dict,
                           probe_gaps=(), margin_ns: int = 50_000_000, keep: int = 20) -> dict:
    """What each of the loop's late wake-ups (``(woke_ns, late_ns, missed)``, after
    ``since_ns``) came with, checked in this order: CPU steal; a stall of the whole machine (the
    stall probe, :mod:`ascento_policy.stall_probe`, a separate process, was stalled at the same
    time: ``probe_gaps`` as ``(end_ns, gap_ns)``); memory-management kernel work. Steal and
    kernel work are each counter's growth in the samples from ``margin_ns`` before the stall
    began (woke - late) to ``margin_ns`` after the wake-up. Pure; times on CLOCK_MONOTONIC;
    ``counters`` as :class:`MachineSampler` keeps them.

    Returns counts (wake-ups and missed ticks per cause, and those with none), the worst
    ``keep`` wake-ups in time order as ``{t_s, late_ms, missed, steal_ms, probe_gap_ms,
    kernel_ms}`` (``t_s`` from ``since_ns``; ``kernel_ms`` only the threads that ran) and
    ``sampled`` (False: no counter samples, steal and kernel work are not attributed).
    """
    rows = []
    for woke_ns, late_ns, missed in late_wakeups:
        if woke_ns < since_ns:
            continue
        stall = (woke_ns - late_ns, woke_ns)
        rows.append({"t_s": round((woke_ns - since_ns) / 1e9, 3),
                     "late_ms": round(late_ns / 1e6, 2), "missed": int(missed),
                     **machine_activity(times_ns, counters, probe_gaps,
                                        (stall[0] - margin_ns, stall[1] + margin_ns), stall)})

    def cause(row) -> str:
        if row["steal_ms"]:
            return "steal"
        if row["probe_gap_ms"]:
            return "machine_stall"
        return "kernel_memory_work" if row["kernel_ms"] else "unexplained"

    out = {"late_wakeups": len(rows)}
    for name in ("steal", "machine_stall", "kernel_memory_work", "unexplained"):
        mine = [r for r in rows if cause(r) == name]
        out[f"late_wakeups_{name}"] = len(mine)
        out[f"missed_ticks_{name}"] = sum(r["missed"] for r in mine)
    worst = sorted(rows, key=lambda r: -r["late_ms"])[:keep]
    out.update(sampled=len(times_ns) >= 2, worst_late_wakeups=sorted(worst, key=lambda r: r["t_s"]))
    return out


def run_benchmark(seconds: float, model: str | None = None, kind: str = "onnx",
                  priority: int = 0, log=print, cpu_latency_us: int = -1) -> dict:
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.experimental import EventsExecutor

    from ascento_policy.node import COMMAND_QOS, build_node
    from ascento_policy.settings import load_settings

    env = dict(os.environ)
    env.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(120, 200)))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    tmp = tempfile.TemporaryDirectory(prefix="ascento_bench_policy_")
    model_path = Path(model) if model else make_actor(Path(tmp.name), kind=kind)
    settings = load_settings(overrides={
        "auto_start": True, "model_path": str(model_path.resolve()),
        # The untrained actor falls over: keep it RUNNING, so every tick does the full work.
        "safety": {"tilt_limit_rad": 3.15}, "realtime_thread_priority": priority,
        "realtime_cpu_latency_us": cpu_latency_us})
    sim_seconds = seconds + WARMUP_S + 10.0
    sim = subprocess.Popen(
        [sys.executable, "-m", "ascento_sim_bridge.node", "--set", "clock_mode=realtime",
         "--duration", f"{sim_seconds:.1f}"], env=env, stderr=subprocess.PIPE, text=True)
    # The machine stall probe: a plain sleeper at the loop's priority, in a process of its own.
    # Its output goes to a file: a pipe nobody reads during the run would fill and stall it.
    probe_log = Path(tmp.name) / "stall_probe.jsonl"
    with open(probe_log, "w") as probe_out:
        probe = subprocess.Popen(
            [sys.executable, "-m", "ascento_policy.stall_probe", "--seconds",
             f"{sim_seconds:.1f}", "--priority", str(priority)], stdout=probe_out,
            stderr=subprocess.STDOUT, text=True)
    if priority > 0:
        from ascento_policy.loop_timing import tune_realtime_thread

        # Before rclpy.init: the DDS threads inherit the policy, so none of them can be
        # preempted by other processes while holding a lock the loop waits for.
        for note in tune_realtime_thread(priority):
            log(f"realtime: {note}")
    rclpy.init()
    node = None
    try:
        node = build_node(settings)
        teleop = rclpy.create_node("bench_teleop", context=node.context)
        goal_pub = teleop.create_publisher(PoseStamped, "goal_pose", COMMAND_QOS)

        def heartbeat():
            msg = PoseStamped()
            msg.header.stamp = teleop.get_clock().now().to_msg()
            msg.pose.position.x, msg.pose.position.z = 1.0, 0.42
            msg.pose.orientation.w = 1.0
            goal_pub.publish(msg)

        teleop.create_timer(0.05, heartbeat)
        restarts = []

        def restart():
            # The operator's policy/start after a fault (the sim lags on a loaded machine).
            if node.controller.safety.state.value == "DAMPING" and not node._auto_start_pending:
                ok, message = node.request_start("bench: restart after a fault")
                restarts.append(message)

        teleop.create_timer(1.0, restart)
        from std_msgs.msg import String

        from ascento_policy.node import LATCHED_QOS

        fault_times = []  # (monotonic ns, "DAMPING: reason") of every fault in the run

        def on_state(msg):
            if msg.data.startswith("DAMPING:") and msg.data != "DAMPING: startup":
                fault_times.append((time.monotonic_ns(), msg.data))

        teleop.create_subscription(String, "policy/state", on_state, LATCHED_QOS)
        executor = EventsExecutor()
        executor.add_node(node)
        executor.add_node(teleop)
        phase = {"name": "waiting for RUNNING", "until": time.monotonic() + 30.0}
        base = {}

        def should_stop() -> bool:
            now = time.monotonic()
            safety = node.controller.safety
            if phase["name"] == "waiting for RUNNING":
                if safety.state.value != "DAMPING":
                    phase.update(name="warm-up", until=now + WARMUP_S)
                elif now > phase["until"]:
                    raise RuntimeError(f"the policy never started: {safety.current_fault}")
            elif phase["name"] == "warm-up" and now >= phase["until"]:
                schedule = node.schedule
                usage = resource.getrusage(resource.RUSAGE_SELF)
                base.update(ticks=schedule.ticks, missed=schedule.missed_ticks,
                            overruns=schedule.overruns, majflt=usage.ru_majflt,
                            minflt=usage.ru_minflt, steal_s=cpu_steal_s(),
                            since_ns=time.monotonic_ns(),
                            late_total=schedule.late_wakeups_total)
                node.stats.reset()
                log(f"measuring {seconds:g} s ...")
                phase.update(name="measuring", until=now + seconds)
            elif phase["name"] == "measuring" and now >= phase["until"]:
                return True
            return False

        sampler = MachineSampler().start()
        try:
            node.run_realtime(executor, should_stop)
        finally:
            sampler.stop()
        schedule = node.schedule
        probe.terminate()
        probe.wait(timeout=10)
        probe_gaps, probe_info = parse_probe_output(probe_log.read_text())
        gaps = [(end_ns, gap_ns) for end_ns, gap_ns, _ in probe_gaps]
        stalls = attribute_late_wakeups(schedule.late_wakeups, base["since_ns"],
                                        sampler.times_ns, sampler.values, gaps)
        measured_gaps = [g for g in probe_gaps if g[0] >= base["since_ns"]]
        stalls["probe"] = {"gaps_over_5_ms": len(measured_gaps),
                           "longest_gap_ms": round(max((g[1] for g in measured_gaps), default=0)
                                                   / 1e6, 1),
                           "gaps_over_20_ms_utc": [g[2] for g in measured_gaps if g[1] > 20e6],
                           "notes": probe_info["notes"]}
        stalls["late_wakeup_threshold_ms"] = schedule.late_threshold_ns / 1e6
        stalls["counters_sampled"] = sorted(sampler.values)
        stalls["samples_skipped"] = sampler.skipped_samples
        # The schedule keeps the latest LATE_WAKEUPS_KEPT: more than that, and the oldest of
        # the window are not attributed.
        stalls["late_wakeups_not_kept"] = max(
            0, schedule.late_wakeups_total - base["late_total"] - stalls["late_wakeups"])
        # A fault (a stale sensor: the sim process stalled) and the machine's work before it.
        stalls["faults"] = []
        for t_ns, reason in fault_times:
            if t_ns < base["since_ns"]:
                continue
            window = (t_ns - FAULT_LOOKBACK_NS, t_ns + 50_000_000)
            stalls["faults"].append({
                "t_s": round((t_ns - base["since_ns"]) / 1e9, 3), "reason": reason,
                **machine_activity(sampler.times_ns, sampler.values, gaps, window, window)})
        summary = node.summary()
        usage = resource.getrusage(resource.RUSAGE_SELF)
        # A page fault in the loop's process (a major one reads from disk) stalls the tick that
        # touches the page; counted over the measured window so that a stall can be told apart.
        machine = {"page_faults_major": usage.ru_majflt - base["majflt"],
                   "page_faults_minor": usage.ru_minflt - base["minflt"]}
        steal_now = cpu_steal_s()
        # Stalls no setting inside a virtual machine removes: its vCPUs were not running.
        machine["cpu_steal_s"] = (None if steal_now is None or base["steal_s"] is None
                                  else round(steal_now - base["steal_s"], 3))
        base = (base["ticks"], base["missed"], base["overruns"])
        result = {
            "seconds": seconds,
            "network": node.actor.network.kind,
            "realtime_thread_priority": priority,
            "cpu_latency_request": summary["cpu_latency_request"],
            "load_average_1min": os.getloadavg()[0],
            "cpus": os.cpu_count(),
            "model": str(model_path) if model else f"untrained MLP 27-{'-'.join(map(str, DEFAULT_HIDDEN))}-6",
            "fingerprint": node.fingerprint,
            "ticks": schedule.ticks - base[0],
            "missed_ticks": schedule.missed_ticks - base[1],
            "overruns": schedule.overruns - base[2],
            **{k: summary[k] for k in (
                "compute_ms_p50", "compute_ms_p99", "compute_ms_max", "bare_inference_ms_p50",
                "bare_inference_ms_p99", "observation_ms_p50", "observation_ms_p99",
                "publish_ms_p50", "publish_ms_p99", "period_error_ms_p50", "period_error_ms_p99",
                "period_error_ms_max", "sensor_to_command_ms_p50", "sensor_to_command_ms_p99",
                "loop_rate_hz", "gc_in_slack_ms_max", "state")},
            **machine,
            # Per minute of ticks: is the p99 the whole run's, or a few bad stretches'?
            "compute_ms_p99_per_minute": [round(v * 1e3, 3) for v in
                                          node.stats.compute_s.chunk_percentiles(99, 3000)],
            "period_error_ms_p99_per_minute": [round(v * 1e3, 3) for v in
                                               node.stats.period_error_s.chunk_percentiles(99, 3000)],
            # Each wake-up >= 2 ms late, with the CPU steal around it: a missed tick that came
            # with steal is the VM's vCPU not running, one without is worth a closer look.
            "stalls": stalls,
            "restarts_after_faults": len(restarts),
            "faults": {k: v for k, v in summary.items() if k.startswith("fault_") and v},
        }
        executor.shutdown()
        teleop.destroy_node()
    finally:
        if probe.poll() is None:
            probe.kill()
            probe.communicate()
        if node is not None:
            node.stop_realtime_loop()
            node.destroy_node()
        rclpy.try_shutdown()
        sim.terminate()
        try:
            _, err = sim.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            sim.kill()
            _, err = sim.communicate()
        tmp.cleanup()
    for line in (err or "").splitlines():
        if line.startswith("ascento_sim summary: "):
            sim_summary = json.loads(line.split(": ", 1)[1])
            result["sim"] = {k: v for k, v in sim_summary.items()
                             if "pacing" in k or "period_error" in k or k in ("periods", "rejected_total")}
    return result


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "policy", help="policy node vs sim node (realtime): compute, inference, period error, "
        "missed ticks, sensor-to-command")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--seconds", type=float, default=30.0,
                        help="measured time after a 3 s warm-up (600 for the 10-minute target)")
    parser.add_argument("--format", choices=("onnx", "torchscript"), default="onnx",
                        help="format of the default untrained actor")
    parser.add_argument("--priority", type=int, default=50,
                        help="SCHED_FIFO priority of the policy process (default 50, as the "
                        "robot computer runs it; 0 = default scheduler, where other processes "
                        "on a shared core preempt ticks)")
    parser.add_argument("--cpu-latency-us", type=int, default=0,
                        help="the policy node's realtime_cpu_latency_us (default 0, as the robot "
                        "computer runs it: idle CPUs poll; -1 = leave the system's idle states, "
                        "whose exit latency then delays every wake-up)")
    parser.add_argument("--model", default=None,
                        help="actor to run (default: an untrained MLP of the training shape)")
    parser.set_defaults(func=_main)


def _main(args) -> int:
    log = (lambda text: print(text, file=sys.stderr)) if args.json else print
    from ascento_core.realtime import check_cpu_latency_us

    problem = check_cpu_latency_us(args.cpu_latency_us)
    if problem:
        print(f"ascento bench policy: --cpu-latency-us {problem}", file=sys.stderr)
        return 2
    result = run_benchmark(args.seconds, args.model, args.format, args.priority, log=log,
                           cpu_latency_us=args.cpu_latency_us)
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:28s} {value}")
    return 0
