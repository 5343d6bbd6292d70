"""rotor_monitor.ros.shm_ports on real files and real flock locks (no DDS): which ports it holds.

The live behaviour (a restarted node beside a running publisher) is test/reliability/test_node_restart.py.
"""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import time

from rotor_monitor.ros import shm_ports


def _locked_elsewhere(path) -> bool:
    """True if another process cannot take the exclusive lock now (flock locks are per open file)."""
    code = (
        "import fcntl, os, sys\n"
        "fd = os.open(sys.argv[1], os.O_RDONLY)\n"
        "try:\n    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\nexcept OSError:\n    sys.exit(3)\n"
    )
    return subprocess.run([sys.executable, "-c", code, str(path)], check=False).returncode == 3


def test_holds_dead_readers_and_mapped_ports_not_live_ones(tmp_path, monkeypatch):
    monkeypatch.delenv(shm_ports.GUARD_ENV, raising=False)
    monkeypatch.delenv("RMW_IMPLEMENTATION", raising=False)
    shm = tmp_path
    for port in (7001, 7413, 7415, 7417, 7419):
        (shm / f"fastrtps_port{port}").write_bytes(b"\0" * 4096)
    (shm / "fastrtps_port7413_el").touch()  # a dead reader's lock: free
    (shm / "fastrtps_port7415_el").touch()  # a live reader's lock: held by another process
    (shm / "fastrtps_port7417_sl").touch()  # a shared (multicast) port
    # 7419: a segment without a lock file (Fast DDS removes it after each zombie test); 7001: the same,
    # and another process maps it
    (shm / "fastrtps_0123456789abcdef_el").touch()  # a data segment's lock, not a port
    holder = (
        "import fcntl, os, sys, time\nfd = os.open(sys.argv[1], os.O_RDONLY)\n"
        "fcntl.flock(fd, fcntl.LOCK_EX)\nprint('locked', flush=True)\ntime.sleep(60)"
    )
    live = subprocess.Popen(
        [sys.executable, "-c", holder, str(shm / "fastrtps_port7415_el")], stdout=subprocess.PIPE, text=True
    )
    # Another process maps port 7001 (no lock file: a publisher's view of a port whose reader went away).
    mapper = subprocess.Popen(
        [sys.executable, "-c", "import mmap, sys, time\nf = open(sys.argv[1], 'r+b')\nm = mmap.mmap(f.fileno(), 4096)\n"
         "print('mapped', flush=True)\ntime.sleep(60)", str(shm / "fastrtps_port7001")],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert live.stdout.readline().strip() == "locked"
        assert mapper.stdout.readline().strip() == "mapped"
        assert shm_ports.mapped_port_segments(shm) == {"fastrtps_port7001"}
        with shm_ports.avoid_stale_ports(shm) as held:
            assert sorted(held.names) == ["fastrtps_port7001", "fastrtps_port7413", "fastrtps_port7419"]
            assert _locked_elsewhere(shm / "fastrtps_port7413_el")
            assert _locked_elsewhere(shm / "fastrtps_port7001_el")  # created for the block
        assert not _locked_elsewhere(shm / "fastrtps_port7413_el"), "released after the block"
        assert (shm / "fastrtps_port7413_el").exists(), "Fast DDS's own lock file is left as it was"
        assert not (shm / "fastrtps_port7001_el").exists(), "the lock file it created is removed"
        assert not (shm / "fastrtps_port7419_el").exists(), "the lock file it created is removed"
        assert not (shm / "fastrtps_port7417_el").exists(), "shared ports are left alone"
    finally:
        for proc in (live, mapper):
            proc.kill()
            proc.wait(10)


def test_off_switch_and_cap(tmp_path, monkeypatch):
    for port in range(7000, 7000 + shm_ports.MAX_HELD + 5):
        (tmp_path / f"fastrtps_port{port}").write_bytes(b"")
        (tmp_path / f"fastrtps_port{port}_el").touch()
        os.utime(tmp_path / f"fastrtps_port{port}", (time.time() - 7100 + port, time.time() - 7100 + port))
    monkeypatch.setenv(shm_ports.GUARD_ENV, "off")
    with shm_ports.avoid_stale_ports(tmp_path) as held:
        assert held.names == []
    monkeypatch.delenv(shm_ports.GUARD_ENV)
    with shm_ports.avoid_stale_ports(tmp_path) as held:
        assert len(held.names) == shm_ports.MAX_HELD
        newest = f"fastrtps_port{7000 + shm_ports.MAX_HELD + 4}"
        assert newest in held.names and "fastrtps_port7000" not in held.names, "the newest segments are held"
    fd = os.open(tmp_path / "fastrtps_port7000_el", os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # all released
    os.close(fd)
