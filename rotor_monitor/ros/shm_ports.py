"""Keep a restarted node off the shared-memory ports a live publisher still holds for a dead reader.

Why (issue 13, item 6; scratch experiments with a 1 kHz publisher and a reader restarted by SIGKILL):
Fast DDS's shared-memory transport (2.14) gives each participant the lowest free port numbers, so a
reader restarted after SIGKILL takes its predecessor's ports. Finding such a port "zombie" (its
lock file free), it removes the segment and creates a new one under the same name; but a publisher
that was sending to the dead reader keeps its mapping of the removed segment (``/dev/shm/
fastrtps_port7413 (deleted)`` in the publisher's ``/proc/PID/maps``) and writes the samples, and its
discovery replies, into it until its own port watchdog finds the dead listener: up to 3.4 s in
most restarts measured, and 10 s or more now and then (the issue's 2 in 40; once over 30 s in a
scratch run), e.g. when the reader died outside its wait, which that watchdog does not look at.
Recreating the subscription does not help (tried): the new reader listens on the same participant
port.

So before the node's participant exists, :func:`avoid_stale_ports` takes Fast DDS's own exclusive
lock (``flock`` on ``<segment>_el``) of every free port that still has a segment (a dead reader's,
or one a publisher recreated for it) or that another live process maps; Fast DDS then finds those
ports in use and takes numbers no segment and no publisher stands behind. The locks are released
once the participant has its ports. At most :data:`MAX_HELD` ports are held (mapped ones first, then
the newest segments), so crash after crash cannot push the node's ports past Fast DDS's 100 tries;
beyond that Fast DDS reuses the oldest as before. Anything unexpected (no ``/dev/shm``, no
permission, another RMW) makes this a no-op: it can only move the node to other ports, never stop
it. ``ROTOR_MONITOR_SHM_PORT_GUARD=off`` turns it off (to see the blindness it prevents).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

SHM_DIR = Path("/dev/shm")
# Fast DDS 2.x names its port segments fastrtps_port<N>, 3.x fastdds_port<N>.
_PORT_SEGMENT = re.compile(r"^(fastrtps|fastdds)_port(\d+)$")


@dataclass
class HeldPorts:
    """The ports kept from the participant while it was created (segment names), for the log."""

    names: list[str] = field(default_factory=list)


def mapped_port_segments(shm_dir: Path = SHM_DIR, proc: Path = Path("/proc")) -> set[str]:
    """Names of Fast DDS port segments in ``shm_dir`` that another live process maps (removed ones too).

    Only mappings on ``shm_dir``'s own file system count: processes in other mount namespaces (each
    with a private /dev/shm) map segments of the same names that have nothing to do with this one.
    """
    try:
        dev = os.stat(shm_dir).st_dev
        pids = [p for p in os.listdir(proc) if p.isdigit() and int(p) != os.getpid()]
    except OSError:
        return set()
    device = f"{os.major(dev):02x}:{os.minor(dev):02x}"
    prefix = f"{shm_dir}/"
    names: set[str] = set()
    for pid in pids:
        try:
            with open(proc / pid / "maps", errors="replace") as handle:
                for line in handle:
                    if prefix not in line:
                        continue
                    fields = line.split(maxsplit=5)
                    if len(fields) < 6 or fields[3] != device:
                        continue
                    name = fields[5].strip().removeprefix(prefix).removesuffix(" (deleted)")
                    if _PORT_SEGMENT.match(name):
                        names.add(name)
        except OSError:  # gone meanwhile, or another user's process: nothing to learn from it
            continue
    return names


GUARD_ENV = "ROTOR_MONITOR_SHM_PORT_GUARD"


def _applies() -> bool:
    """Fast DDS (the default RMW) and not turned off."""
    rmw = os.environ.get("RMW_IMPLEMENTATION", "") or "rmw_fastrtps_cpp"
    return rmw.startswith("rmw_fastrtps") and os.environ.get(GUARD_ENV, "on").lower() not in ("off", "0", "false")


#: At most this many ports are held; beyond it the oldest segments are left to Fast DDS to reuse.
MAX_HELD = 32


def port_segments(shm_dir: Path = SHM_DIR) -> list[str]:
    """The Fast DDS port segments in ``shm_dir``, newest first.

    Which of them a live reader holds is found when the lock is taken. One whose reader died is what
    a restarted node must not take: Fast DDS either removes and recreates it (its lock file free)
    while a publisher keeps the old one, or, with no lock file left (Fast DDS removes it after each
    zombie test), health-checks the dead reader's listener for a second before it gives up on it.
    """
    found: list[tuple[float, str]] = []
    try:
        entries = list(os.scandir(shm_dir))
    except OSError:
        return []
    for entry in entries:
        if _PORT_SEGMENT.match(entry.name):
            with contextlib.suppress(OSError):
                found.append((entry.stat(follow_symlinks=False).st_mtime, entry.name))
    return [name for _, name in sorted(found, reverse=True)]


@contextlib.contextmanager
def avoid_stale_ports(shm_dir: Path = SHM_DIR) -> Iterator[HeldPorts]:
    """Hold Fast DDS's lock of every free port that has a segment or that another live process maps.

    Create the node's participant (its first rclpy node) inside the block: Fast DDS then takes port
    numbers with no segment and no publisher behind them. Both kinds are needed: a publisher keeps
    the segment it mapped when a reader died, removed or not, and a dead reader's segment is found
    by name even when no process maps it at the moment of the look. A port whose lock a live reader
    holds is skipped (Fast DDS skips it anyway); so are shared (multicast) ports. A lock file this
    creates is removed again at the end.
    """
    held = HeldPorts()
    fds: list[tuple[int, Path, bool]] = []
    try:
        if _applies() and shm_dir.is_dir():
            mapped = sorted(mapped_port_segments(shm_dir))
            candidates = list(dict.fromkeys([*mapped, *port_segments(shm_dir)]))
            for name in candidates:
                if len(fds) >= MAX_HELD:
                    break
                if (shm_dir / f"{name}_sl").exists():
                    continue  # a shared port (discovery multicast): not a reader's own port
                lock = shm_dir / f"{name}_el"
                existed = lock.exists()
                try:
                    fd = os.open(lock, os.O_RDONLY | os.O_CREAT | os.O_NOFOLLOW, 0o666)
                except OSError:
                    continue
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:  # a live reader holds it (or flock is refused): Fast DDS decides
                    os.close(fd)
                    continue
                fds.append((fd, lock, not existed))
                held.names.append(name)
        yield held
    finally:
        for fd, lock, created in fds:
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_UN)
            with contextlib.suppress(OSError):
                os.close(fd)
            if created:
                with contextlib.suppress(OSError):
                    lock.unlink()
