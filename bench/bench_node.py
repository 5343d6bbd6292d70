"""Benchmark of the rotor_monitor node at a sustained speed rate (default 1 kHz for 60 s).

Runs in a network + mount namespace of its own (re-executes itself under ``unshare -n -m`` with a
private /dev/shm): the node (``rotor-monitor run``), the speed publisher (``rotor-monitor simulate
--type jointstate``, header stamp = publication time) and a listener (this file, ``--listener``)
are separate processes over Fast DDS shared memory.

Figures:
- samples published / received by the node / states published / states received (drops),
- latency sample stamp -> state publication: the state's DDS source timestamp minus the sample's
  header stamp (median, p99, max),
- node CPU (median of 1 s samples, percent of one core) and RSS (start, end, max: flat or not),
- baseline measured in the same run: MonitorEngine.process alone in this process (ms per sample),
  and the ratio node CPU time per sample / engine time per sample.

Usage: ``.venv/bin/python bench/bench_node.py [--seconds 60] [--rate-hz 1000] [--executor fast|single|multi]``
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import signal
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rotor_monitor.ros.dds_env import with_dds_env

REPO = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
CLI = "import sys; from rotor_monitor.cli import main; sys.exit(main())"
#: The node: ``rotor-monitor run`` with MonitorEngine.process timed in the node's own thread (two
#: time.thread_time calls, about 1 us a sample), so that the engine's share of the node's CPU between
#: its first and its last sample is measured where it runs, not guessed from the baseline.
NODE_CLI = """
import atexit, sys, time
from rotor_monitor.engine.engine import MonitorEngine
plain = MonitorEngine.process
acc = {"engine_s": 0.0, "n": 0, "first": None, "last": None}
def process(self, stamp_ns, speed):
    t0 = time.thread_time()
    result = plain(self, stamp_ns, speed)
    acc["engine_s"] += time.thread_time() - t0
    acc["n"] += 1
    acc["last"] = (time.process_time(), acc["engine_s"], acc["n"])
    if acc["first"] is None:
        acc["first"] = acc["last"]
    return result
MonitorEngine.process = process
def report():
    if acc["first"] is not None:
        (c0, e0, n0), (c1, e1, n1) = acc["first"], acc["last"]
        sys.stderr.write(f"ENGINE_SHARE {c1 - c0!r} {e1 - e0!r} {n1 - n0}\\n")
atexit.register(report)
from rotor_monitor.cli import main
sys.exit(main())
"""
INSIDE = "ROTOR_MONITOR_BENCH_INSIDE"
_STAMP = struct.Struct("<iI")


def listener(out_path: str, seconds: float) -> int:
    """Subscribe raw to the node's states; per state write (source_ts - header stamp) in ns."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rotor_monitor_msgs.msg import RotorState

    from rotor_monitor.ros import qos

    rclpy.init()
    node = rclpy.create_node("bench_listener")
    latencies: list[int] = []
    last_input: dict[str, str] = {}

    # A deep reader queue: a listener starved for a moment by the busy machine must not lose states
    # the node did publish (the figures are about the node).
    deep = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
    states = node.create_subscription(RotorState, "/rotor_monitor/state", lambda *_: None, deep, raw=True)
    diags = node.create_subscription(DiagnosticArray, "/diagnostics", lambda *_: None, qos.DIAGNOSTICS)
    print("LISTENER READY", file=sys.stderr, flush=True)
    # Polled every 5 ms without an executor: the latency is the state's own DDS source timestamp, so
    # when it is read does not matter, and the listener takes little of the 2 cores from the node.
    deadline = time.monotonic() + seconds
    try:
        while rclpy.ok() and time.monotonic() < deadline:
            while (taken := states.handle.take_message(RotorState, True)) is not None:
                cdr, info = taken
                sec, nsec = _STAMP.unpack_from(cdr, 4)  # header.stamp right after the CDR header
                latencies.append(info["source_timestamp"] - (sec * 1_000_000_000 + nsec))
            while (taken := diags.handle.take_message(DiagnosticArray, False)) is not None:
                for status in taken[0].status:
                    if status.name.endswith("speed input"):
                        last_input.clear()
                        last_input.update({kv.key: kv.value for kv in status.values})
            time.sleep(0.005)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    Path(out_path).write_text(json.dumps({"latencies_ns": latencies, "input": last_input}))
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def engine_baseline(samples: int = 6000) -> float:
    """ms per MonitorEngine.process on a 1 kHz-like stream: 100 -> 220 rad/s with 0.2 rad/s noise."""
    import numpy as np

    from rotor_monitor.config import default_config_path, load_config
    from rotor_monitor.engine.engine import MonitorEngine

    engine = MonitorEngine(load_config(default_config_path()))
    rng = np.random.default_rng(1)
    speeds = (np.linspace(100.0, 220.0, samples) + rng.normal(0.0, 0.2, samples)).tolist()
    start = time.perf_counter()
    for k, speed in enumerate(speeds):
        engine.process(1 + k * 1_000_000, speed)
    return (time.perf_counter() - start) / samples * 1e3


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    return ordered[min(len(ordered) - 1, round(q / 100 * (len(ordered) - 1)))]


def bench(seconds: float, rate_hz: float, executor: str) -> dict:
    import psutil

    env = {**with_dds_env(os.environ), "PYTHONUNBUFFERED": "1"}
    work = Path(tempfile.mkdtemp(prefix="bench_node_"))
    procs: list[subprocess.Popen] = []

    def start(args: list[str], name: str) -> subprocess.Popen:
        proc = subprocess.Popen(
            args, stdout=(work / f"{name}.out").open("wb"), stderr=(work / f"{name}.err").open("wb"),
            env=env, cwd=REPO,
        )  # fmt: skip
        procs.append(proc)
        return proc

    def wait_text(name: str, text: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while text not in (work / f"{name}.err").read_text(errors="replace"):
            if time.monotonic() > deadline:
                raise RuntimeError(f"{name}: no {text!r} in {timeout_s:g} s: {(work / f'{name}.err').read_text()}")
            time.sleep(0.05)

    try:
        baseline_ms = engine_baseline()
        node = start(
            [PYTHON, "-c", NODE_CLI, "run", "--executor", executor, "--ros-args",
             "-p", "speed_type:=sensor_msgs/msg/JointState", "-p", "joint_name:=pump_shaft"],
            "node",
        )  # fmt: skip
        wait_text("node", "monitoring", 120)
        out = work / "listener.json"
        start([PYTHON, __file__, "--listener", str(out), "--seconds", str(seconds + 60)], "listener")
        wait_text("listener", "LISTENER READY", 60)
        time.sleep(1.0)  # discovery of the listener's subscriptions
        ramp = seconds / 3
        profile = f"0:100,{ramp:g}:220,{2 * ramp:g}:220,{seconds:g}:100"
        sim = start(
            [PYTHON, "-c", CLI, "simulate", "--type", "jointstate", "--topic", "/speed", "--rate-hz", f"{rate_hz:g}",
             "--profile", profile, "--noise-rad-s", "0.2", "--wait-subscribers", "1"],
            "sim",
        )  # fmt: skip
        ps = psutil.Process(node.pid)
        workers = ps.children(recursive=True)  # helper processes of the node (none expected)
        ps.cpu_percent(None)
        cpu_start = ps.cpu_times()
        workers_start = [w.cpu_times() for w in workers]
        cpu: list[float] = []
        rss: list[int] = []
        others = {"publisher": psutil.Process(sim.pid), "listener": psutil.Process(procs[1].pid)}
        others_cpu: dict[str, float] = {}
        while sim.poll() is None:
            time.sleep(1.0)
            cpu.append(ps.cpu_percent(None))
            rss.append(ps.memory_info().rss)
            for name, proc in others.items():
                with contextlib.suppress(psutil.Error):
                    times = proc.cpu_times()
                    others_cpu[name] = times.user + times.system
        cpu_end = ps.cpu_times()
        workers_end = [w.cpu_times() for w in workers]
        time.sleep(2.5)  # the last states and one more diagnostics report
        node.send_signal(signal.SIGINT)
        node_rc = node.wait(30)
        listener_proc = procs[1]
        listener_proc.send_signal(signal.SIGINT)
        listener_proc.wait(60)
        result = json.loads(out.read_text())
        sim_err = (work / "sim.err").read_text()
        if "published " not in sim_err:
            raise RuntimeError(f"the speed publisher failed: {sim_err}")
        published = int(sim_err.split("published ")[1].split()[0])
        lat_ms = [v / 1e6 for v in result["latencies_ns"]]
        node_input = result["input"]
        cpu_s = (cpu_end.user + cpu_end.system) - (cpu_start.user + cpu_start.system)
        worker_s = sum((b.user + b.system) - (a.user + a.system) for a, b in zip(workers_start, workers_end))
        received = int(node_input.get("samples_received", -1))
        share = (work / "node.err").read_text(errors="replace").split("ENGINE_SHARE ")
        node_s, engine_s, between = (float(v) for v in share[1].split()[:3]) if len(share) > 1 else (math.nan,) * 3
        return {
            "seconds": seconds,
            "rate_hz": rate_hz,
            "executor": executor,
            "samples_published": published,
            "samples_received_by_node": received,
            "states_published": int(node_input.get("states_published", -1)),
            "samples_lost_seen_by_node": int(node_input.get("samples_lost", -1)),
            "states_received": len(lat_ms),
            "latency_median_ms": statistics.median(lat_ms) if lat_ms else float("nan"),
            "latency_p99_ms": percentile(lat_ms, 99),
            "latency_max_ms": max(lat_ms) if lat_ms else float("nan"),
            "node_cpu_median_pct": statistics.median(cpu) if cpu else float("nan"),
            "node_rss_start_mib": rss[min(2, len(rss) - 1)] / 2**20 if rss else float("nan"),
            "node_rss_end_mib": rss[-1] / 2**20 if rss else float("nan"),
            "node_rss_max_mib": max(rss) / 2**20 if rss else float("nan"),
            "node_cpu_ms_per_sample": cpu_s / max(received, 1) * 1e3,
            "worker_cpu_ms_per_sample": worker_s / max(received, 1) * 1e3,
            "workers": len(workers),
            "publisher_cpu_ms_per_sample": others_cpu.get("publisher", math.nan) / max(published, 1) * 1e3,
            "listener_cpu_ms_per_sample": others_cpu.get("listener", math.nan) / max(published, 1) * 1e3,
            "baseline_engine_ms_per_sample": baseline_ms,
            "in_node_cpu_ms_per_sample": node_s / between * 1e3,
            "in_node_engine_ms_per_sample": engine_s / between * 1e3,
            "node_exit_code": node_rc,
            "publisher_summary": sim_err.strip().splitlines()[-1] if sim_err.strip() else "",
        }
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(10)
        shutil.rmtree(work, ignore_errors=True)


def report(r: dict) -> None:
    drops = r["samples_published"] - r["states_received"]
    head = f"{r['seconds']:g} s of speed at {r['rate_hz']:g} Hz, executor {r['executor']}"
    print(f"bench_node: {head}")
    print(f"  publisher: {r['publisher_summary']}")
    print(
        f"  samples published {r['samples_published']}, received by the node {r['samples_received_by_node']}, "
        f"states published {r['states_published']}, states received {r['states_received']} (lost {drops}; "
        f"the node's own count of lost input samples: {r['samples_lost_seen_by_node']})"
    )
    print(
        f"  latency sample stamp -> state publication: median {r['latency_median_ms']:.2f} ms, "
        f"p99 {r['latency_p99_ms']:.2f} ms, max {r['latency_max_ms']:.1f} ms"
    )
    print(
        f"  node CPU median {r['node_cpu_median_pct']:.0f} % of a core, {r['node_cpu_ms_per_sample']:.3f} ms CPU per "
        f"sample; RSS {r['node_rss_start_mib']:.1f} MiB after 3 s -> {r['node_rss_end_mib']:.1f} MiB at the end "
        f"(max {r['node_rss_max_mib']:.1f})"
    )
    print(
        f"  helper processes of the node {r['workers']}: {r['worker_cpu_ms_per_sample']:.3f} ms CPU per sample; "
        f"node and helpers together {r['node_cpu_ms_per_sample'] + r['worker_cpu_ms_per_sample']:.3f} ms"
    )
    print(
        f"  the other processes on the same 2 cores: publisher {r['publisher_cpu_ms_per_sample']:.3f} ms CPU per "
        f"sample, listener {r['listener_cpu_ms_per_sample']:.3f} ms (both from their start, set-up included)"
    )
    ratio = (r["node_cpu_ms_per_sample"] + r["worker_cpu_ms_per_sample"]) / r["baseline_engine_ms_per_sample"]
    print(
        f"  baseline (same run): MonitorEngine.process alone {r['baseline_engine_ms_per_sample']:.3f} ms per sample; "
        f"node and helpers CPU per sample / engine alone = {ratio:.2f}"
    )

    rest = r["in_node_cpu_ms_per_sample"] - r["in_node_engine_ms_per_sample"]
    print(
        f"  inside the node, first to last sample: {r['in_node_cpu_ms_per_sample']:.3f} ms CPU per sample, of which "
        f"the engine {r['in_node_engine_ms_per_sample']:.3f} ms "
        f"({100 * r['in_node_engine_ms_per_sample'] / r['in_node_cpu_ms_per_sample']:.0f} %) and the rest "
        f"(ROS, DDS, recording, encoding, timers) {rest:.3f} ms = {rest * r['rate_hz'] / 10:.0f} % of a core at "
        f"{r['rate_hz']:g} Hz"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    parser.add_argument("--executor", choices=("fast", "single", "multi"), default="fast")
    parser.add_argument("--json", action="store_true", help="also print the figures as JSON")
    parser.add_argument("--listener", metavar="OUT", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.listener:
        return listener(args.listener, args.seconds)
    if os.environ.get(INSIDE) != "1":
        if os.geteuid() != 0 or not shutil.which("unshare"):
            print("bench_node: needs root and unshare (it runs in a network namespace of its own)", file=sys.stderr)
            return 2
        script = 'mount -t tmpfs tmpfs /dev/shm && ip link set lo up && exec "$0" "$@"'
        cmd = ["unshare", "-n", "-m", "--propagation", "private", "bash", "-c", script, PYTHON, __file__]
        return subprocess.call([*cmd, *(argv if argv is not None else sys.argv[1:])], env={**os.environ, INSIDE: "1"})
    result = bench(args.seconds, args.rate_hz, args.executor)
    report(result)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
