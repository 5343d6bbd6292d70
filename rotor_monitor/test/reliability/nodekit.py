"""Shared parts of the node reliability tests and benchmarks: sample numbering, process figures, bags.

Every speed sample k has a unique value ``speed_of(k)`` (a triangle wave through the first critical
speed plus k * 1e-10 rad/s), so a state, a recorded message or a missing one names its sample.
The node and its peers run in a test.ros.harness.RosNamespace; loadgen.py publishes, loadprobe.py
listens; both are started with ``script(...)`` below.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGE = HERE.parents[1]  # the package folder rotor_monitor/ (config/)
PYTHON = sys.executable

LOW_RAD_S, HIGH_RAD_S = 100.0, 220.0  # through the default rotor's 1x criticals near 155 rad/s
PERIOD_SAMPLES = 20_000  # one triangle up and down (20 s at 1 kHz)
TAG_RAD_S = 1e-10  # per sample index: makes every value unique (quantized wave + tag)
STATE_TOPIC = "/rotor_monitor/state"
_F64 = struct.Struct("<d")
_U32 = struct.Struct("<I")


def speed_of(k: int, period: int = PERIOD_SAMPLES) -> float:
    """Speed of sample k (rad/s): a triangle wave quantized to 1e-3 rad/s plus k * 1e-10 rad/s."""
    phase = (k % period) / period
    tri = LOW_RAD_S + (HIGH_RAD_S - LOW_RAD_S) * (1.0 - abs(2.0 * phase - 1.0))
    return round(tri, 3) + k * TAG_RAD_S


def index_of(speed: float, period: int = PERIOD_SAMPLES, hint: int | None = None) -> int:
    """Sample index of a speed value (exact inverse of speed_of, searched near ``hint``)."""
    guess = round((speed - round(speed, 3)) / TAG_RAD_S) if hint is None else hint
    for k in (guess, *range(max(guess - 50, 0), guess + 50)):
        if k >= 0 and speed_of(k, period) == speed:
            return k
    return -1


def indices_of(speeds: list[float], period: int = PERIOD_SAMPLES) -> list[int]:
    """Indices of a sequence of speeds in publication order (each search starts at the last one)."""
    out: list[int] = []
    expected = 0
    table: dict[float, int] | None = None
    for speed in speeds:
        if speed_of(expected, period) == speed:
            k = expected
        else:
            if table is None:
                top = max(len(speeds) * 4, 100_000)
                table = {speed_of(i, period): i for i in range(top)}
            k = table.get(speed, -1)
        out.append(k)
        expected = k + 1 if k >= 0 else expected
    return out


def speed_of_float64_cdr(cdr: bytes) -> float:
    """std_msgs/Float64 CDR (little-endian): the 4-byte encapsulation header, then the double."""
    return _F64.unpack_from(cdr, 4)[0] if len(cdr) >= 12 else float("nan")


def rotor_state_stamp_and_speed(cdr: bytes) -> tuple[int, float]:
    """header.stamp (ns) and speed_raw_rad_s of a RotorState CDR without deserializing it."""
    sec, nsec = struct.unpack_from("<iI", cdr, 4)
    n = _U32.unpack_from(cdr, 12)[0]  # frame_id length (with NUL)
    pos = 12 + 4 + n - 4  # offset in the payload (after the 4-byte encapsulation header)
    pos = (pos + 7) & ~7
    return sec * 1_000_000_000 + nsec, _F64.unpack_from(cdr, 4 + pos)[0]


# --------------------------------------------------------------------------- processes


@dataclass(frozen=True)
class ProcStats:
    rss_bytes: int
    fds: int
    cpu_s: float  # user + system since start
    threads: int


def proc_stats(pid: int) -> ProcStats:
    """Memory, open file descriptors, CPU time and threads of a process (from /proc)."""
    ticks = os.sysconf("SC_CLK_TCK")
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    cpu_s = (int(fields[11]) + int(fields[12])) / ticks
    threads = int(fields[17])
    rss = 0
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                rss = int(line.split()[1]) * 1024
    fds = len(os.listdir(f"/proc/{pid}/fd"))
    return ProcStats(rss, fds, cpu_s, threads)


def child_pids(pid: int) -> list[int]:
    """The direct children of a process (a node starts none), from /proc."""
    out: list[int] = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/children") as f:
            out.extend(int(c) for c in f.read().split())
    return out


def script(name: str) -> list[str]:
    return [PYTHON, str(HERE / name)]


def node_args(namespace: str = "", topic: str = "", params: dict[str, object] | None = None) -> list[str]:
    """``rotor-monitor run`` arguments: a pump namespace, a speed topic, parameters."""
    ros: list[str] = []
    if namespace:
        ros += ["-r", f"__ns:=/{namespace}"]
    if topic:
        ros += ["-p", f"speed_topic:={topic}"]
    for key, value in (params or {}).items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        ros += ["-p", f"{key}:={text}"]
    return ["run", "--ros-args", *ros] if ros else ["run"]


def wait_file(path: Path, timeout_s: float) -> dict:
    """Wait for a JSON file written by loadgen/loadprobe at exit."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists():
            try:
                return json.loads(path.read_text())
            except json.JSONDecodeError:
                pass
        time.sleep(0.05)
    raise AssertionError(f"{path} not written within {timeout_s:g} s")


class ForkServer:
    """test/reliability/nodefork.py in a RosNamespace: one real node process per start(), forked from a
    process that imported rclpy and the node once (a start costs the node's own start-up, not the
    imports). Threads may start nodes at once."""

    def __init__(self, ns, folder: Path) -> None:
        import threading

        self.folder = folder
        folder.mkdir(parents=True, exist_ok=True)
        self.proc = ns.start([PYTHON, str(HERE / "nodefork.py"), str(folder)], name="nodefork")
        self.proc.wait_for("NODEFORK READY", 120)
        self.count = 0
        self._lock = threading.Lock()

    def start(self, args: list[str], name: str) -> tuple[int, Path]:
        """Fork ``rotor-monitor ARGS``; its pid and its stderr file."""
        _, pid, err = self._request(args, name)
        return pid, err

    def node(self, args: list[str], name: str) -> ForkedNode:
        """Fork ``rotor-monitor ARGS`` as a ForkedNode (the parts of harness.Proc a node test uses)."""
        req, pid, err = self._request(args, name)
        return ForkedNode(name, pid, err, req.with_suffix(".rc"))

    def _request(self, args: list[str], name: str) -> tuple[Path, int, Path]:
        with self._lock:
            self.count += 1
            req = self.folder / f"req_{self.count:04d}.json"
        err = self.folder / f"{name}.err"
        tmp = req.with_suffix(".tmp")
        tmp.write_text(json.dumps({"args": args, "out": str(self.folder / f"{name}.out"), "err": str(err)}))
        tmp.replace(req)
        pid_file = req.with_suffix(".pid")
        deadline = time.monotonic() + 30
        while not pid_file.exists():
            assert self.proc.alive(), self.proc.tail()
            assert time.monotonic() < deadline, "the fork server did not start the node"
            time.sleep(0.005)
        return req, int(pid_file.read_text()), err

    def stop(self) -> None:
        self.proc.stop(signal.SIGTERM, 30)


class ForkedNode:
    """A node forked by ForkServer, with harness.Proc's interface: its exit status comes from the server
    (its parent), which writes it once it has reaped the node."""

    def __init__(self, name: str, pid: int, err: Path, rc_file: Path) -> None:
        self.name = name
        self.pid = pid
        self.err_path = err
        self.out_path = err.with_suffix(".out")
        self.rc_file = rc_file

    @property
    def stderr(self) -> str:
        return self.err_path.read_text(errors="replace") if self.err_path.exists() else ""

    @property
    def stdout(self) -> str:
        return self.out_path.read_text(errors="replace") if self.out_path.exists() else ""

    @property
    def returncode(self) -> int | None:
        if not self.rc_file.exists():
            return None
        text = self.rc_file.read_text()
        return int(text) if text else -signal.SIGKILL

    def alive(self) -> bool:
        return self.returncode is None

    def send_signal(self, sig: int) -> None:
        if self.alive():
            os.kill(self.pid, sig)

    def wait(self, timeout_s: float) -> int:
        deadline = time.monotonic() + timeout_s
        while (code := self.returncode) is None:
            if time.monotonic() > deadline:
                self.kill()
                raise AssertionError(f"{self.name} did not exit within {timeout_s:g} s:\n{self.tail()}")
            time.sleep(0.005)
        return code

    def wait_for(self, pattern: str, timeout_s: float) -> re.Match:
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while not (match := regex.search(self.stderr)):
            if not self.alive():
                raise AssertionError(f"{self.name} exited ({self.returncode}) before {pattern!r}:\n{self.tail()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"{self.name}: no {pattern!r} within {timeout_s:g} s:\n{self.tail()}")
            time.sleep(0.02)
        return match

    def kill(self) -> None:
        if self.alive():
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
            deadline = time.monotonic() + 10
            while self.alive() and time.monotonic() < deadline:
                time.sleep(0.005)

    def tail(self, lines: int = 30) -> str:
        out = "\n".join(self.stdout.splitlines()[-lines:])
        err = "\n".join(self.stderr.splitlines()[-lines:])
        return f"--- stdout of {self.name}:\n{out}\n--- stderr of {self.name}:\n{err}"


# --------------------------------------------------------------------------- bags


def bag_speed_values(bag: Path, topic: str = "/speed") -> list[float]:
    """Speed values recorded on ``topic`` in a complete bag, in log-time order (mcap reader)."""
    from mcap.reader import make_reader

    values: list[tuple[int, float]] = []
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as handle:
            for _, _channel, message in make_reader(handle).iter_messages(topics=[topic]):
                values.append((message.log_time, speed_of_float64_cdr(message.data)))
    values.sort(key=lambda x: x[0])
    return [v for _, v in values]


def bag_counts(bag: Path) -> dict[str, int]:
    """Messages per topic by the independent rosbags reader."""
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def bag_bytes(bag: Path) -> int:
    return sum(p.stat().st_size for p in bag.glob("*.mcap"))


def assert_replay_keeps_the_promise(bag: Path, out: Path) -> None:
    """Replay a node's bag into ``out``: its RotorState and Alert messages come back, in order, within
    --verify's promise (node and replay are two processes); at least one state."""
    from rotor_monitor.recording.replay import ALERT, ROTOR_STATE, compare_with_recorded, replay

    replay(bag, output=out, progress=False)
    diffs = compare_with_recorded(bag, out)
    assert diffs[ROTOR_STATE].recorded > 0, diffs[ROTOR_STATE].text()
    for msgtype in (ROTOR_STATE, ALERT):
        comparison = diffs[msgtype]
        assert comparison.recorded == comparison.replayed and comparison.ok, comparison.text()


# --------------------------------------------------------------------------- stalls


def stall_thread(tid: int, seconds: float) -> float:
    """Stop one thread of another process for ``seconds`` and let it go on; return how long it stood.

    ptrace(PTRACE_SEIZE) + PTRACE_INTERRUPT stops just that thread (SIGSTOP would stop the whole
    process, Fast DDS's receive threads with it, whose shared-memory port another participant's
    watchdog then declares dead within a second). The main thread of a node (tid = pid) is where it
    takes and processes samples, so stopping it is a node that falls behind while DDS goes on
    queueing its input: a real stall of the node, not a slow host. Needs root (or CAP_SYS_PTRACE).
    """
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.ptrace.argtypes = [ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p]
    seize, interrupt, detach, wall = 0x4206, 0x4207, 17, 0x40000000

    def call(request: int, what: str) -> None:
        if libc.ptrace(request, tid, None, None) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"ptrace {what} of thread {tid}: {os.strerror(err)}")

    call(seize, "seize")
    try:
        call(interrupt, "interrupt")
        os.waitpid(tid, wall)
        start = time.monotonic()
        time.sleep(seconds)
        return time.monotonic() - start
    finally:
        call(detach, "detach")
