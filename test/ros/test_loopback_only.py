"""Nothing listens beyond loopback: the project's DDS processes hold sockets on 127.0.0.1 (or ::1) only.

With config/fastdds_loopback.xml (rotor_monitor/ros/dds_env.py) the node, ``simulate``, ``echo`` and
``record`` discover each other and exchange data in one fresh network namespace, every socket each of
them holds (its child processes included) is bound to a loopback address, and the data goes over
shared memory (the namespace's UDP counters grow by far less than one datagram per delivered sample).
The same check on the environment the project used before (FASTDDS_BUILTIN_TRANSPORTS=SHM and
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, no profile), on the profile with LOCALHOST (rmw_fastrtps adds
a UDP transport of its own for LOCALHOST) and on a stray profile in the working folder without
SKIP_DEFAULT_XML_FILE finds sockets bound to 0.0.0.0.

Sockets are read from the namespace's /proc/<pid>/net/{udp,udp6,tcp,tcp6,raw,raw6} and matched to
processes by the socket inodes of /proc/<pid>/fd, sampled every 0.1 s while the processes run.
"""

from __future__ import annotations

import ipaddress
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from rotor_monitor.ros.dds_env import PROFILE_VARIABLE
from test.ros.harness import Proc, RosNamespace

pytestmark = [pytest.mark.live, pytest.mark.timeout(240)]

TABLES = ("udp", "udp6", "tcp", "tcp6", "raw", "raw6")
SAMPLES = 1001  # 0..5 s at 200 Hz


@dataclass(frozen=True)
class Sock:
    """One inet socket of the namespace."""

    table: str
    address: str
    port: int
    inode: int

    @property
    def loopback(self) -> bool:
        return ipaddress.ip_address(self.address).is_loopback

    def __str__(self) -> str:
        return f"{self.table} {self.address}:{self.port}"


def _address(hex_address: str) -> str:
    """/proc/net/* prints each 32-bit word of the address in host byte order."""
    raw = bytes.fromhex(hex_address)
    if sys.byteorder == "little":
        raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    return str(ipaddress.ip_address(raw))


def namespace_sockets(pid: int) -> dict[int, Sock]:
    """Every inet socket of the network namespace of ``pid``, by inode."""
    out = {}
    for table in TABLES:
        path = Path(f"/proc/{pid}/net/{table}")
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            address, port = fields[1].split(":")
            sock = Sock(table, _address(address), int(port, 16), int(fields[9]))
            out[sock.inode] = sock
    return out


def process_tree(pid: int) -> set[int]:
    """``pid`` and its descendants (the node's lookahead worker, for one)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    tree, grew = {pid}, True
    while grew:
        more = {child for child, parent in parents.items() if parent in tree} - tree
        tree |= more
        grew = bool(more)
    return tree


def socket_inodes(pids: set[int]) -> set[int]:
    inodes = set()
    for pid in pids:
        try:
            fds = list(Path(f"/proc/{pid}/fd").iterdir())
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(int(target[8:-1]))
    return inodes


class SocketWatch:
    """The inet sockets of the namespace and of each named process, gathered over repeated samples."""

    def __init__(self, ns: RosNamespace) -> None:
        self.ns = ns
        self.every: dict[int, Sock] = {}
        self.held: dict[str, set[Sock]] = {}

    def sample(self, procs: list[Proc]) -> None:
        table = namespace_sockets(self.ns.pid)
        self.every.update(table)
        for proc in procs:
            if proc.alive():
                mine = socket_inodes(process_tree(proc.popen.pid))
                self.held.setdefault(proc.name, set()).update(table[i] for i in mine if i in table)

    def watch(self, procs: list[Proc], until: Proc, timeout_s: float) -> None:
        """Sample every 0.1 s until ``until`` exits."""
        deadline = time.monotonic() + timeout_s
        while until.alive() and time.monotonic() < deadline:
            self.sample(procs)
            time.sleep(0.1)

    def not_loopback(self) -> list[str]:
        return sorted(str(s) for s in self.every.values() if not s.loopback)


def udp_in_datagrams(pid: int) -> int:
    """InDatagrams of the namespace's UDP counters (/proc/<pid>/net/snmp)."""
    lines = [line.split() for line in Path(f"/proc/{pid}/net/snmp").read_text().splitlines() if line.startswith("Udp:")]
    return int(lines[1][lines[0].index("InDatagrams")])


def test_node_simulate_echo_record_bind_only_loopback(can_unshare, tmp_path):
    from rosbags.highlevel import AnyReader

    ns = RosNamespace(tmp_path)
    try:
        watch = SocketWatch(ns)
        node = ns.rotor_monitor("run", name="node")
        node.wait_for(r"monitoring \S+ on /speed", 60)
        echo = ns.rotor_monitor("echo", "/rotor_monitor/state", "--count", "3", "--timeout-s", "90", name="echo")
        bag = tmp_path / "bag"
        record = ns.rotor_monitor("record", "-o", str(bag), "/speed", "/rotor_monitor/state", name="record")
        record.wait_for(r"recording /rotor_monitor/state", 60)
        watch.sample([node, echo, record])
        udp_before = udp_in_datagrams(ns.pid)
        sim = ns.rotor_monitor(
            "simulate", "--profile", "0:0,5:100", "--rate-hz", "200", "--wait-subscribers", "2",
            "--wait-timeout-s", "60", name="simulate",
        )  # fmt: skip
        procs = [node, echo, record, sim]
        watch.watch(procs, until=sim, timeout_s=120)
        assert sim.wait(10) == 0, sim.tail()
        udp_data = udp_in_datagrams(ns.pid) - udp_before
        assert echo.wait(60) == 0, echo.tail()
        assert record.stop(signal.SIGINT) == 0, record.tail()
        assert node.stop(signal.SIGINT) == 0, node.tail()
    finally:
        ns.close()

    # Discovery and data worked between all of them.
    assert f"published {SAMPLES} samples on /speed" in sim.stderr, sim.tail()
    assert echo.stdout.count("speed_raw_rad_s:") == 3, echo.tail()
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    # (how many arrive depends on the host's load: the speed input is best effort; bench/ measures loss)
    assert set(counts) == {"/speed", "/rotor_monitor/state"}, counts
    assert 0 < counts["/speed"] <= SAMPLES and 0 < counts["/rotor_monitor/state"] <= SAMPLES, counts
    # The profile was loaded (no XML error; each process has its UDP transport on 127.0.0.1) ...
    for proc in procs:
        assert "XMLPARSER" not in proc.stdout + proc.stderr, proc.tail()
        assert watch.held.get(proc.name), f"{proc.name}: no socket at all, the profile is not in effect"
    # ... and nothing in the namespace, of these processes or any other, is bound beyond loopback.
    assert not watch.not_loopback(), watch.not_loopback()
    for name, socks in watch.held.items():
        assert all(s.loopback for s in socks), (name, sorted(map(str, socks)))
    # Shared memory carried the data: over UDP, every message the recorder got would be a datagram
    # received (and as many again for the node's speed samples). Discovery alone, which does go over
    # UDP, was about 450 datagrams against 2,000 recorded messages (a UDP-only profile: 3,600).
    recorded = sum(counts.values())
    print(f"loopback only: {udp_data} UDP datagrams received while {recorded} messages were recorded")
    assert udp_data < recorded / 2, f"{udp_data} UDP datagrams received while {recorded} messages were recorded"


STRAY_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor><transport_id>any</transport_id><type>UDPv4</type></transport_descriptor>
  </transport_descriptors>
  <participant profile_name="stray" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>any</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
"""


def test_the_same_check_finds_binds_beyond_loopback(can_unshare, tmp_path):
    """The bad cases, at once in one namespace (each process's own sockets are told apart):

    - the node with the environment the project used before (LOCALHOST, no profile);
    - echo with the profile but LOCALHOST (rmw_fastrtps adds its own UDP transport);
    - echo in a folder holding a DEFAULT_FASTRTPS_PROFILES.xml (a UDP transport on every interface)
      without SKIP_DEFAULT_XML_FILE, which Fast DDS then loads over the project's profile;
    and, as the control, echo in that folder with the project's environment: loopback only.
    """
    ns = RosNamespace(tmp_path)
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "DEFAULT_FASTRTPS_PROFILES.xml").write_text(STRAY_PROFILE)
    listen = ("echo", "/nothing", "--type", "std_msgs/msg/Float64")
    localhost = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    try:
        bad = [
            ns.rotor_monitor("run", name="node_localhost_no_profile", env={**localhost, PROFILE_VARIABLE: None}),
            ns.rotor_monitor(*listen, name="echo_profile_localhost", env=localhost),
            ns.rotor_monitor(*listen, name="echo_stray_profile_loaded", env={"SKIP_DEFAULT_XML_FILE": None}, cwd=stray),
        ]
        control = ns.rotor_monitor(*listen, name="echo_stray_profile_skipped", cwd=stray)
        watch = SocketWatch(ns)

        def done() -> bool:
            beyond = all(any(not s.loopback for s in watch.held.get(p.name, ())) for p in bad)
            return beyond and len(watch.held.get(control.name, ())) >= 3  # discovery in and out, user data in

        deadline = time.monotonic() + 90
        while not done() and time.monotonic() < deadline and all(p.alive() for p in [*bad, control]):
            watch.sample([*bad, control])
            time.sleep(0.1)
        watch.sample([*bad, control])
    finally:
        ns.close()
    for proc in bad:
        socks = watch.held.get(proc.name, set())
        assert any(not s.loopback for s in socks), (proc.name, sorted(map(str, socks)), proc.tail())
    socks = watch.held.get(control.name, set())
    assert socks and all(s.loopback for s in socks), sorted(map(str, socks))
