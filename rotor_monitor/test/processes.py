"""Independent command lines run side by side, each in a fresh process of its own (CI time: a
command that waits on one core leaves the other idle)."""

from __future__ import annotations

import subprocess
from collections.abc import Sequence


def run_together(
    commands: Sequence[Sequence[str]],
    *,
    timeout: float,
    envs: Sequence[dict[str, str] | None] | None = None,
    at_a_time: int | None = None,
    **popen: object,
) -> list[subprocess.CompletedProcess]:
    """Run ``commands`` (each with its env from ``envs``, the same other Popen arguments), ``at_a_time``
    at once (None: all), and give each its completed process (text output), in order. None waits for
    another: each has its own ``timeout`` (s); on a timeout the ones still running are killed."""
    envs = [None] * len(commands) if envs is None else envs
    step = at_a_time or max(len(commands), 1)
    done: list[subprocess.CompletedProcess] = []
    for first in range(0, len(commands), step):
        procs = [
            subprocess.Popen(list(args), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)
            for args, env in zip(commands[first : first + step], envs[first : first + step])
        ]
        try:
            for proc in procs:
                out, err = proc.communicate(timeout=timeout)
                done.append(subprocess.CompletedProcess(proc.args, proc.returncode, out, err))
        finally:
            for proc in procs:
                if proc.poll() is None:
                    proc.kill()
                    proc.communicate()
    return done
