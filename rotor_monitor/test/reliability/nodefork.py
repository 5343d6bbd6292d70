"""Fork server for cheap node restarts: imports rclpy and the node once, then forks one
``rotor-monitor ARGS`` process per request (a real process with its own DDS participant, killed
with SIGKILL like the real fault), so a restart costs the node's own start-up, not 2-4 s of imports.

Requests are files ``<dir>/req_<n>.json`` ({"args": [...], "out": path, "err": path}); for each the
server forks a child running the CLI with those arguments (stdout and stderr to the files) and
writes the child's pid to ``<dir>/req_<n>.pid``, and once the child has ended its exit status to
``<dir>/req_<n>.rc`` (as subprocess gives it: the exit code, or minus the signal that ended it).
Nothing of ROS is initialised before the fork (rclpy starts no thread on import). The child starts
as ``python -c CLI_CODE ARGS`` does: SIGINT raises KeyboardInterrupt, SIGTERM has its default action,
and it ends with ``sys.exit`` (a normal interpreter exit: threads joined, atexit handlers run).
Prints ``NODEFORK READY`` on stderr; ends at SIGINT/SIGTERM, killing the children still running.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))


def _write(path: Path, text: str) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def main() -> int:
    folder = Path(sys.argv[1])
    import rclpy  # noqa: F401  (the point: imported once, before the forks)

    import rotor_monitor.ros.node  # noqa: F401
    from rotor_monitor.cli import main as cli_main

    stop = {"now": False}
    signal.signal(signal.SIGINT, lambda *_: stop.update(now=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    children: dict[int, Path] = {}  # pid -> its request
    print("NODEFORK READY", file=sys.stderr, flush=True)
    while not stop["now"]:
        for req in sorted(folder.glob("req_*.json")):
            pid_file = req.with_suffix(".pid")
            if pid_file.exists():
                continue
            spec = json.loads(req.read_text())
            pid = os.fork()
            if pid == 0:  # the node process, as `python -c CLI_CODE ARGS` starts
                signal.signal(signal.SIGINT, signal.default_int_handler)
                signal.signal(signal.SIGTERM, signal.SIG_DFL)
                out = os.open(spec["out"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                err = os.open(spec["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                os.dup2(out, 1)
                os.dup2(err, 2)
                sys.exit(cli_main(spec["args"]))  # leaves main() and ends the interpreter as a fresh one does
            children[pid] = req
            _write(pid_file, str(pid))
        for pid, req in list(children.items()):  # reap the ended ones, keep their exit status
            try:
                done, status = os.waitpid(pid, os.WNOHANG)
            except ChildProcessError:
                done, status = pid, None
            if done:
                del children[pid]
                _write(req.with_suffix(".rc"), "" if status is None else str(os.waitstatus_to_exitcode(status)))
        time.sleep(0.005)
    for pid in list(children):
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
