"""A restarted node is never blind (issue 13, item 6): real processes, real DDS, one RosNamespace.

Fast DDS gives a reader restarted after SIGKILL its predecessor's port numbers, which a publisher
goes on sending to for the dead reader's lease, racing the new reader for the port's shared-memory
segment (rotor_monitor/ros/participant_id.py says how this was found). ``rotor-monitor run`` gives
its participant an ID (and so ports) of its own, the free one its host's nodes used least recently,
and, as a safety net, the node recreates its speed subscription when a publisher is matched but
nothing arrives (``_watch_speed_input``).

Restarts are cheap: test/reliability/nodefork.py forks each node from a process that imported rclpy
and the node once, the rotor config has few Campbell points, and every node is
killed with SIGKILL (the real fault). The node logs how long after "monitoring ... on" its first
speed sample came; that is the figure here.
"""

from __future__ import annotations

import itertools
import json
import os
import re
import signal
import statistics
import time
from pathlib import Path

import pytest

from test.reliability import nodekit as nk
from test.ros.harness import RosNamespace

pytestmark = [pytest.mark.live, pytest.mark.timeout(300)]

RESTARTS = int(os.environ.get("ROTOR_MONITOR_RESTART_TRIALS", "40"))
STRICT = os.environ.get("ROTOR_MONITOR_STRICT_LOAD") == "1"
STRICT_MAX_S = 2.0  # the bound: first sample within 2 s of "monitoring ... on", every restart
# Default suite (a slow shared host, maybe a CPU hog): bounds the old blindness cannot meet. With
# ROTOR_MONITOR_PARTICIPANT_ID=auto (Fast DDS picks the ports, as before): median 2.30 s, max 3.31 s
# (24 restarts), and on another run blind for good from the 17th; with the fix median 0.005 s, max
# 1.27 s (docs/node.md has the figures; the rest of the tail is discovery, see config/fastdds_loopback.xml).
DEFAULT_MEDIAN_S = 0.5
DEFAULT_MAX_S = 8.0
GIVE_UP_S = 30.0  # a restart with no sample this long is blind (counted as GIVE_UP_S)
FIRST = re.compile(r"first speed sample ([0-9.]+) s after monitoring started")
PARTICIPANT = re.compile(r"DDS participant ID (\d+) ")
RESULTS: dict[str, object] = {}  # for bench/bench_reliability.py


def _rotor_config(tmp_path: Path) -> Path:
    """The default rotor with 12 Campbell points: the node starts in a fraction of a second."""
    text = (nk.PACKAGE / "config" / "pump_rotor.yaml").read_text()
    assert "campbell_points: 59" in text
    path = tmp_path / "rotor_fast_start.yaml"
    path.write_text(text.replace("campbell_points: 59", "campbell_points: 12"))
    return path


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:  # a zombie (not reaped yet) is dead: its locks are released
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):  # reaped meanwhile
        return False


def _wait_gone(pid: int, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while _alive(pid):
        assert time.monotonic() < deadline, f"node {pid} still alive {timeout_s:g} s after SIGKILL"
        time.sleep(0.005)


def _wait_first_sample(pid: int, err: Path, timeout_s: float) -> float | None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = err.read_text(errors="replace") if err.exists() else ""
        match = FIRST.search(text)
        if match:
            return float(match.group(1))
        assert _alive(pid), f"the node died:\n{text[-3000:]}"
        time.sleep(0.01)
    return None


def test_restarted_node_gets_samples_at_once(can_unshare, tmp_path):
    """40 nodes in a row, each SIGKILLed at a random moment after its first sample, beside a 1 kHz
    publisher that never stops: every one gets its first sample at once (strict: within 2 s of
    "monitoring ... on"; default suite: median and maximum bounds that the old 1.5-10 s blindness
    cannot meet)."""
    import random

    rng = random.Random(13_6)
    ns = RosNamespace(tmp_path / "ns")
    try:
        gen = ns.start([*nk.script("loadgen.py"), "--topic", "/restart/speed", "--rate-hz", "1000", "--forever",
                        "--wait-subscribers", "0"], name="gen")  # fmt: skip
        gen.wait_for("LOADGEN START", 60)
        server = nk.ForkServer(ns, tmp_path / "nodes")
        config = _rotor_config(tmp_path)
        args = ["run", "--ros-args", "-r", "__ns:=/restart", "-p", f"rotor_config:={config}",
                "-p", "recording.enabled:=false"]  # fmt: skip
        firsts: list[float] = []
        ids: list[int | None] = []
        resubscribed = 0
        for i in range(RESTARTS):
            pid, err = server.start(args, f"node{i:02d}")
            first = _wait_first_sample(pid, err, GIVE_UP_S)
            text = err.read_text(errors="replace")
            chosen = PARTICIPANT.search(text)
            ids.append(int(chosen.group(1)) if chosen else None)
            resubscribed += "subscription recreated" in text
            firsts.append(GIVE_UP_S if first is None else first)
            # A random moment of its life, the samples flowing at 1 kHz (20-200 of them): the kill lands
            # anywhere in the node's and Fast DDS's work on them, as at 0.05-0.5 s, our earlier choice
            # (the issue fixes 40 restarts, not their length; CI time: about 6 s).
            time.sleep(rng.uniform(0.02, 0.2))
            os.kill(pid, signal.SIGKILL)
            _wait_gone(pid)  # restarted once dead, as a supervisor does (a dying node still holds its ports)
        assert gen.alive(), gen.tail()
        server.stop()
        gen.stop(signal.SIGINT, 30)
    finally:
        ns.close()
    median, worst = statistics.median(firsts), max(firsts)
    slow = sorted(f for f in firsts if f > 0.1)
    reused = min((j - i for i in range(len(ids)) for j in range(i + 1, len(ids)) if ids[i] == ids[j]), default=None)
    RESULTS.update(restarts=len(firsts), first_sample_median_s=median, first_sample_max_s=worst,
                   participant_ids=len(set(ids)), resubscribed=resubscribed)  # fmt: skip
    print(f"\n{len(firsts)} restarts beside a 1 kHz publisher: first sample after 'monitoring ... on' "
          f"median {median:.3f} s, max {worst:.3f} s; over 0.1 s: {[round(s, 3) for s in slow]}; "
          f"participant IDs {ids} (an ID again after {reused} restarts at the soonest); "
          f"subscription recreated in {resubscribed}")  # fmt: skip
    assert all(f < GIVE_UP_S for f in firsts), f"blind restarts: {[i for i, f in enumerate(firsts) if f >= GIVE_UP_S]}"
    if STRICT:
        assert worst <= STRICT_MAX_S, f"first sample after {worst:.3f} s (> {STRICT_MAX_S} s)"
    else:
        assert median <= DEFAULT_MEDIAN_S, f"median first sample after {median:.3f} s"
        assert worst <= DEFAULT_MAX_S, f"first sample after {worst:.3f} s (> {DEFAULT_MAX_S} s)"
    # Every restart had an ID of its own, none its predecessor's (Fast DDS would give each the same).
    assert None not in ids, ids
    assert all(a != b for a, b in itertools.pairwise(ids)), ids


def _speed_statuses(probe_out: dict) -> list[dict]:
    return [s for s in probe_out["statuses"] if s["name"] == "speed input"]


def test_matched_but_silent_publisher_recreates_the_subscription(can_unshare, tmp_path):
    """The detection and recovery path: a publisher that is matched but sends nothing makes the node
    recreate its speed subscription (after 5 s: counted and said on the speed-input status); once it
    sends, the recreated subscription gets the samples, the count stops and the note goes."""
    ns = RosNamespace(tmp_path / "ns")
    try:
        node = ns.rotor_monitor("run", "--ros-args", "-r", "__ns:=/silent",
                                "-p", f"rotor_config:={_rotor_config(tmp_path)}", "-p", "recording.enabled:=false",
                                "-p", "diagnostics_period_s:=0.25", name="node")  # fmt: skip
        node.wait_for(r"monitoring \S+ on", 90)
        probe = ns.start([*nk.script("loadprobe.py"), "--node", "/silent/rotor_monitor", "--no-states",
                          "--out", str(tmp_path / "probe.json")], name="probe")  # fmt: skip
        probe.wait_for("LOADPROBE READY", 60)
        go = tmp_path / "go"
        gen = ns.start([*nk.script("loadgen.py"), "--topic", "/silent/speed", "--rate-hz", "100", "--forever",
                        "--hold-until", str(go)], name="gen")  # fmt: skip
        gen.wait_for("LOADGEN HOLDING", 60)
        node.wait_for(r"subscription recreated \(1 in all\)", 30)
        go.touch()
        node.wait_for(FIRST.pattern, 30)
        time.sleep(1.0)  # a few diagnostics reports with samples
        gen.stop(signal.SIGINT, 30)
        probe.stop(signal.SIGINT, 30)
        assert node.stop(signal.SIGINT, 30) == 0, node.tail()
    finally:
        ns.close()
    statuses = _speed_statuses(json.loads((tmp_path / "probe.json").read_text()))
    before = [s for s in statuses if int(s["values"]["samples_received"]) == 0]
    after = [s for s in statuses if int(s["values"]["samples_received"]) > 0]
    noted = [s for s in before if int(s["values"]["subscription_recreated"]) >= 1]
    assert noted, [(s["values"]["subscription_recreated"], s["message"]) for s in before]
    assert "subscription recreated" in noted[-1]["message"], noted[-1]["message"]
    assert after, "the recreated subscription got the samples"
    counts = {int(s["values"]["subscription_recreated"]) for s in after}
    assert counts == {int(noted[-1]["values"]["subscription_recreated"])}, "no recreation once samples flow"
    assert "subscription recreated" not in after[-1]["message"], after[-1]["message"]
    assert int(after[-1]["values"]["states_published"]) == int(after[-1]["values"]["samples_received"])
    print(f"\nsilent matched publisher: subscription recreated {sorted(counts)} time(s); statuses before the first "
          f"sample said: {noted[-1]['message']!r}")  # fmt: skip
