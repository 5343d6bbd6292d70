"""Faults of the whole node (real process, real DDS, real files): kills, full and read-only disks,
a speed publisher that dies and comes back, a node restarted under a listening dashboard.

Each check starts ``rotor-monitor run`` processes in one fresh network + mount namespace
(test/ros/harness.py), feeds them with test/reliability/loadgen.py (every sample numbered by its
value) and listens with loadprobe.py. What a bag must hold is decided from the publisher's own
log of when each sample left, never from the node's word.
"""

from __future__ import annotations

import itertools
import json
import os
import random
import signal
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from test.reliability import nodekit as nk
from test.ros.harness import RosNamespace

pytestmark = [pytest.mark.live, pytest.mark.timeout(420)]

KILL_TRIALS = int(os.environ.get("ROTOR_MONITOR_KILL_TRIALS", "20"))  # the issue asks for at least 20
SIGNAL_TRIALS = (signal.SIGINT, signal.SIGTERM, signal.SIGINT, signal.SIGTERM)
LANES = 4
TRIAL_RATE_HZ = 50.0
PROXIMITY = "critical_speed_proximity"
RESULTS: dict[str, list] = {}  # for bench/bench_reliability.py


@pytest.fixture(scope="module")
def ns(can_unshare, tmp_path_factory):
    space = RosNamespace(tmp_path_factory.mktemp("reliability_faults"))
    yield space
    space.close()


def _statuses(probe_out: dict, name: str) -> list[dict]:
    return [s for s in probe_out["statuses"] if s["name"] == name]


# --------------------------------------------------------------------------- kills and signals


@dataclass
class Trial:
    index: int
    sig: int
    folder: Path
    lane: int = 0
    ready_wall_ns: int = 0  # the node said "monitoring": subscribed and recording
    kill_wall_ns: int = 0
    processed: tuple[tuple[int, float], ...] = ()  # (receive time, speed) of this node's states at the listener
    node_rc: int | None = None
    node_err: str = ""
    error: str = ""

    @property
    def topic(self) -> str:
        return f"/lane{self.lane}/speed"


def _lane_states(probe) -> list[tuple[int, float]]:
    out = []
    for line in probe.stdout.splitlines():
        if line.startswith("S "):
            _, recv, speed = line.split()
            out.append((int(recv), float(speed)))
    return out


# A restarted node gets samples from the running publisher at once (test_node_restart.py times it);
# this long without its first state at the listener is a failure, not a retry.
FIRST_STATE_S = 30.0


def _start_and_wait_for_samples(server: nk.ForkServer, trial: Trial, probe):
    name = f"lane{trial.lane}"
    params = {"recording.enabled": True, "recording.folder": str(trial.folder)}
    before = len(_lane_states(probe))
    node = server.node(nk.node_args(name, topic=trial.topic, params=params), name=f"node_t{trial.index:02d}")
    node.wait_for(r"monitoring \S+ on", 90)
    trial.ready_wall_ns = time.time_ns()
    deadline = time.monotonic() + FIRST_STATE_S
    while time.monotonic() < deadline:
        firsts = [t for t, _ in _lane_states(probe)[before:] if t >= trial.ready_wall_ns]
        if firsts:  # it matched the running publisher and processes samples
            RESULTS.setdefault("restarted node: first state after ready s", []).append(
                (firsts[0] - trial.ready_wall_ns) / 1e9
            )
            return node, before
        assert node.alive(), node.tail()
        time.sleep(0.02)
    node.kill()
    raise AssertionError(f"the restarted node got no sample within {FIRST_STATE_S:g} s of 'monitoring ... on'")


def _run_trial(server: nk.ForkServer, trial: Trial, probe, rng: random.Random) -> None:
    """One node of the lane (same name each time): record, wait for its first state, signal at random."""
    node = None
    try:
        node, before = _start_and_wait_for_samples(server, trial, probe)
        time.sleep(rng.uniform(0.3, 2.5))  # a random moment of the recording
        trial.kill_wall_ns = time.time_ns()
        node.send_signal(trial.sig)
        trial.node_rc = node.wait(30)
        trial.node_err = node.stderr
        time.sleep(0.2)  # states in flight reach the listener
        trial.processed = tuple((t, v) for t, v in _lane_states(probe)[before:] if t >= trial.ready_wall_ns)
    except Exception as exc:  # reported by the test with the trial's name
        trial.error = f"{type(exc).__name__}: {exc}"
        if node is not None:
            node.kill()


def _recorded(trial: Trial, bag: Path) -> list[int]:
    """Indices of the speed samples in a bag: published ones, in order, including every sample whose
    state reached the listener more than 1 s before the signal (the node had handed it to the recorder)."""
    got = nk.indices_of(nk.bag_speed_values(bag, trial.topic))
    assert -1 not in got, "every recorded speed value is a published sample"
    # In order, none twice (a gap is a sample the DDS queue dropped on a starved machine: not the recorder's).
    assert all(b > a for a, b in itertools.pairwise(got)), "the recorded samples are in order, none twice"
    first = got[0] if got else nk.index_of(trial.processed[0][1]) if trial.processed else 0
    index = {nk.speed_of(k): k for k in range(max(0, first - 20_000), first + len(got) + 20_000)}
    must = [index.get(v, -1) for t, v in trial.processed if t < trial.kill_wall_ns - 1_000_000_000]
    missing = sorted(set(must) - set(got))
    assert not missing, f"{len(missing)} samples processed before the last second missing (first {missing[:3]})"
    # What was lost: the samples the node processed (their states reached the listener) that are not
    # in the bag; the figure is how long before the signal the first of them was processed (0 if none).
    # (Not the time since the last recorded sample: that also counts moments the node processed nothing.)
    recorded = set(got)
    unrecorded = [t for t, v in trial.processed if index.get(v, -1) not in recorded]
    RESULTS.setdefault(f"{signal.Signals(trial.sig).name} lost s", []).append(
        (trial.kill_wall_ns - min(unrecorded)) / 1e9 if unrecorded else 0.0
    )
    return got


def _check_sigkill_bag(trial: Trial) -> str:
    """Repair the torn bag; it must hold everything the node processed up to 1 s before the kill."""
    from rotor_monitor.recording.repair import repair_bag

    bags = list(trial.folder.iterdir())
    assert len(bags) == 1, bags
    bag = bags[0]
    report = repair_bag(bag)
    counts = nk.bag_counts(bag)  # rosbags opens the repaired bag
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == sum(counts.values()) == report.messages
    got = _recorded(trial, bag)
    assert counts.get(f"/lane{trial.lane}/rotor_monitor/state", 0) >= len(got) - TRIAL_RATE_HZ
    lost = RESULTS.get("SIGKILL lost s", [float("nan")])[-1]
    return f"{bag.name}: {len(got)} samples; processed but not in the bag: the last {lost:.2f} s before the kill"


def _check_complete_bag(trial: Trial) -> str:
    """After SIGINT/SIGTERM: exit 0, every file intact, metadata.yaml exact, nothing processed missing."""
    from mcap.reader import make_reader

    from rotor_monitor.recording.repair import is_intact

    assert trial.node_rc == 0, trial.node_err[-2000:]
    assert "recording finished" in trial.node_err
    bags = list(trial.folder.iterdir())
    assert len(bags) == 1, bags
    bag = bags[0]
    files = sorted(bag.glob("*.mcap"))
    assert files and all(is_intact(f) for f in files)
    summary_total = 0
    for f in files:
        with f.open("rb") as handle:
            summary_total += make_reader(handle).get_summary().statistics.message_count
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = nk.bag_counts(bag)
    assert meta["message_count"] == summary_total == sum(counts.values())
    per_topic = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert per_topic == counts
    got = _recorded(trial, bag)
    return f"{bag.name}: complete, {len(got)} samples"


def test_sigkill_sigint_sigterm_during_recording(ns, tmp_path):
    """20 SIGKILLs at random moments: every bag repairs and holds all but the last second; SIGINT and
    SIGTERM: every bag complete as it is. Trials run in a few lanes in parallel, each with one
    publisher and one listener running throughout and a new node (same name) per trial; what the
    node processed is what its states, seen by the listener, say.

    Each trial's node is a process of its own forked by test/reliability/nodefork.py (nodekit.ForkServer,
    as test_node_restart.py does), which imported rclpy and the node once: the node runs the CLI's
    `run` from its start-up on, records, and is signalled as a process started by `python -c` is; a
    start costs the node's start-up, not 1-2 s of imports times 24 on two cores (CI time: about 12 s).
    Nodes exec'd as users start them are signalled in test/ros/test_node_live.py, the disk test below
    and the docs' command blocks."""
    rng = random.Random(20261214)
    sigs = [signal.SIGKILL] * KILL_TRIALS + list(SIGNAL_TRIALS)
    rng.shuffle(sigs)
    trials = [Trial(i, sig, tmp_path / f"trial{i:02d}" / "bags", lane=i % LANES) for i, sig in enumerate(sigs)]
    gens = []
    for lane in range(LANES):
        gens.append(ns.start(
            [*nk.script("loadgen.py"), "--topic", f"/lane{lane}/speed", "--rate-hz", f"{TRIAL_RATE_HZ:g}",
             "--forever", "--wait-subscribers", "0", "--log", str(tmp_path / f"lane{lane}.json")],
            name=f"gen_lane{lane}",
        ))  # fmt: skip
    probes = [
        ns.start([*nk.script("loadprobe.py"), "--node", f"/lane{lane}/rotor_monitor", "--no-wait", "--stream-states",
                  "--out", str(tmp_path / f"lane{lane}_probe.json")], name=f"probe_lane{lane}")
        for lane in range(LANES)
    ]
    server = nk.ForkServer(ns, tmp_path / "nodes")
    for gen in gens:
        gen.wait_for("LOADGEN START", 60)
    for probe in probes:
        probe.wait_for("LOADPROBE READY", 60)

    def lane(items: list[Trial], seed: int) -> None:
        lane_rng = random.Random(seed)
        for trial in items:
            _run_trial(server, trial, probes[trial.lane], lane_rng)

    threads = [threading.Thread(target=lane, args=(trials[i::LANES], i)) for i in range(LANES)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(400)
    server.stop()
    for proc in (*gens, *probes):  # all at once, then wait for each (one SIGINT each): they end independently
        proc.popen.send_signal(signal.SIGINT)
    for proc in (*gens, *probes):
        proc.wait(60)
    failures, lines = [], []
    for trial in trials:
        kind = signal.Signals(trial.sig).name
        try:
            assert not trial.error, trial.error
            line = _check_sigkill_bag(trial) if trial.sig == signal.SIGKILL else _check_complete_bag(trial)
            lines.append(f"{kind}: {line}")
            RESULTS.setdefault(kind, []).append(True)
        except AssertionError as exc:
            failures.append(f"trial {trial.index} ({kind}): {exc}")
            RESULTS.setdefault(kind, []).append(False)
    print("\n".join(lines))
    assert not failures, "\n".join(failures)
    assert sum(RESULTS["SIGKILL"]) >= KILL_TRIALS


# --------------------------------------------------------------------------- full and read-only disks


def _mount_tmpfs(target: Path, options: str) -> None:
    target.mkdir(parents=True, exist_ok=True)
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(target)], capture_output=True,
                            text=True, check=False)  # fmt: skip
    if result.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs ({result.stderr.strip()})")


def _umount(target: Path) -> None:
    subprocess.run(["umount", "-l", str(target)], capture_output=True, check=False)


def test_full_disk_and_read_only_folder_keep_monitoring(can_unshare, tmp_path):
    """Recording into a 256 KiB tmpfs (full after a second) and into a read-only tmpfs: every sample the
    node receives still gives a state, alerts still fire, and diagnostics say why recording stopped.

    (A folder turned read-only mid-run cannot be staged: Linux refuses to remount a file system
    read-only while the recorder holds a file open for writing.)"""
    full, ro_start = tmp_path / "full", tmp_path / "ro_start"
    mounts = [(full, "size=256k"), (ro_start, "ro,size=64k")]
    mounted: list[Path] = []
    space = None
    try:
        for target, options in mounts:
            _mount_tmpfs(target, options)
            mounted.append(target)
        space = RosNamespace(tmp_path / "ns")  # created after the mounts: it sees them
        cases = {"full": full, "ro_start": ro_start}
        nodes, probes, gens = {}, {}, {}
        for name, folder in cases.items():
            nodes[name] = space.rotor_monitor(
                *nk.node_args(name, params={"recording.enabled": True, "recording.folder": str(folder),
                                            "diagnostics_period_s": 0.5}),
                name=f"node_{name}",
            )  # fmt: skip
        for name, proc in nodes.items():
            proc.wait_for(r"monitoring \S+ on", 90)
            out = tmp_path / f"{name}.json"
            probes[name] = space.start(
                [*nk.script("loadprobe.py"), "--node", f"/{name}/rotor_monitor", "--out", str(out)],
                name=f"probe_{name}",
            )
        for probe in probes.values():
            probe.wait_for("LOADPROBE READY", 60)
        for name in cases:
            # 100 -> 220 -> 100 rad/s in 8 s at 100 Hz: through the critical twice, alerts each time.
            gens[name] = space.start(
                [*nk.script("loadgen.py"), "--topic", f"/{name}/speed", "--rate-hz", "100", "--seconds", "8",
                 "--period", "800", "--log", str(tmp_path / f"{name}_gen.json")],
                name=f"gen_{name}",
            )  # fmt: skip
        for gen in gens.values():
            assert gen.wait(90) == 0, gen.tail()
        time.sleep(1.5)  # the last states and diagnostics
        for probe in probes.values():
            probe.stop(signal.SIGINT, 60)
        for proc in nodes.values():
            assert proc.alive(), proc.tail()
            assert proc.stop(signal.SIGINT, 30) == 0, proc.tail()
        reasons = {"full": "No space left on device", "ro_start": "Read-only file system"}
        for name in cases:
            out = json.loads((tmp_path / f"{name}.json").read_text())
            gen = json.loads((tmp_path / f"{name}_gen.json").read_text())
            published = len(gen["times_ns"])
            got = nk.indices_of([s[2] for s in out["states"]], period=800)
            # Every sample the node received gave one state, in order (samples the DDS queue dropped
            # on a starved machine never reached it: a load figure, see test_node_load.py).
            values = _statuses(out, "speed input")[-1]["values"]
            assert -1 not in got and got == sorted(set(got)), f"{name}: states of published samples, once, in order"
            assert int(values["samples_received"]) == int(values["states_published"]) == len(got), values
            assert len(got) >= published // 2, f"{name}: only {len(got)} of {published} samples reached the node"
            RESULTS.setdefault("disk test samples lost before the node", []).append(published - len(got))
            rec = _statuses(out, "recording")
            bad = [s for s in rec if s["level"] == 2]
            assert bad, f"{name}: recording never reported ERROR: {rec[-1:]}"
            assert reasons[name] in bad[-1]["message"], bad[-1]
            assert "recording stopped" in bad[-1]["message"], bad[-1]
            stopped_ns = bad[0]["recv_ns"]
            if name == "full":
                assert any(s["level"] == 0 for s in rec if s["recv_ns"] < stopped_ns), "recording ran at first"
            later = [a for a in out["alerts"] if a["recv_ns"] > stopped_ns and a["concern"] == PROXIMITY]
            assert any(a["active"] and a["level"] == 2 for a in later), f"{name}: no ERROR alert after the stop"
            after = [s for s in out["states"] if s[0] > stopped_ns]
            assert len(after) >= len(got) // 4, f"{name}: states stopped with the recording"
            RESULTS.setdefault(f"disk {name}", []).append(True)
    finally:
        if space is not None:
            space.close()
        for target in mounted:
            _umount(target)


# --------------------------------------------------------------------------- publisher death, node restart


def _alerts(proc) -> list[dict]:
    return [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]


def _wait_alert(proc, predicate, timeout_s: float, after: int = 0) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for alert in _alerts(proc)[after:]:
            if predicate(alert):
                return alert
        assert proc.alive(), proc.tail()
        time.sleep(0.05)
    seen = [(a["code"], a["active"]) for a in _alerts(proc)]
    raise AssertionError(f"no such alert within {timeout_s:g} s; got {seen}")


def test_publisher_dies_and_returns_then_node_restarts_under_a_dashboard(ns, tmp_path):
    """STALE when the speed publisher dies, recovery when it returns; after a node SIGKILL and restart
    the dashboard (never restarted) gets the current alert again from the new node (transient local)."""
    name = "dash"
    folder = tmp_path / "bags"
    node_args = nk.node_args(name, params={"recording.enabled": True, "recording.folder": str(folder)})
    node = ns.rotor_monitor(*node_args, name="node_dash1")
    node.wait_for(r"monitoring \S+ on", 90)
    dash = ns.start(
        [*nk.script("loadprobe.py"), "--node", f"/{name}/rotor_monitor", "--no-states", "--stream",
         "--out", str(tmp_path / "dash.json")],
        name="dashboard",
    )  # fmt: skip
    dash.wait_for("LOADPROBE READY", 60)

    def publisher(start: int, label: str):
        # 155.3 rad/s: on the first 1x critical, inside its required margin (ERROR at once).
        gen = ns.start(
            [*nk.script("loadgen.py"), "--topic", f"/{name}/speed", "--rate-hz", "100", "--forever",
             "--constant", "155.3", "--start", str(start)],
            name=label,
        )  # fmt: skip
        gen.wait_for("LOADGEN START", 60)
        return gen

    def is_error(a: dict) -> bool:
        return a["code"] == "CRITICAL_PROXIMITY" and a["active"] and a["level"] == 2

    gen = publisher(0, "gen1")
    first_error = _wait_alert(dash, is_error, 20)
    # The publisher dies (SIGKILL: no goodbye): STALE within the stale timeout (1 s) plus a check period.
    gen.popen.kill()
    died_ns = time.time_ns()
    n = len(_alerts(dash))
    stale = _wait_alert(dash, lambda a: a["code"] == "STALE_INPUT" and a["active"], 10, after=n)
    assert stale["level"] == 3 and stale["recv_ns"] - died_ns < 5e9
    # It comes back: STALE clears.
    n = len(_alerts(dash))
    gen = publisher(100_000, "gen2")
    _wait_alert(dash, lambda a: a["code"] == "STALE_INPUT" and not a["active"], 20, after=n)
    RESULTS.setdefault("publisher dies and returns", []).append(True)

    # The node dies under the dashboard and is restarted; the publisher keeps going.
    node.popen.kill()
    node.wait(10)
    n = len(_alerts(dash))
    restarted_ns = time.time_ns()
    node2 = ns.rotor_monitor(*node_args, name="node_dash2")
    node2.wait_for(r"monitoring \S+ on", 90)
    again = _wait_alert(dash, is_error, 30, after=n)
    assert again["stamp_ns"] > restarted_ns > first_error["stamp_ns"], "the alert comes from the new node"
    # A dashboard that joins only now gets the current alert from the history (transient local).
    late = ns.start(
        [*nk.script("loadprobe.py"), "--node", f"/{name}/rotor_monitor", "--no-states", "--stream",
         "--out", str(tmp_path / "late.json")],
        name="late_dashboard",
    )  # fmt: skip
    _wait_alert(late, is_error, 30)
    gen.stop(signal.SIGINT, 30)
    for proc in (late, dash):
        proc.stop(signal.SIGINT, 30)
    assert node2.stop(signal.SIGTERM, 30) == 0, node2.tail()
    bags = sorted(folder.iterdir())
    assert len(bags) == 2, "the restarted node starts a new bag, the torn one is left for repair"
    RESULTS.setdefault("node restart under a dashboard", []).append(True)
