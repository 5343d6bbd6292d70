"""Eigenvalues solved ahead in a second process, for a caller holding a backlog of speed samples.

One speed sample costs about half LAPACK (``dgeev`` of the 2n x 2n state matrix) and half Python
(labels, margins, alerts). numpy holds the GIL for a single matrix, so a thread cannot overlap the
two; a second process can. When the node finds several samples queued, the engine predicts the
speeds it will solve at (:meth:`MonitorEngine.solve_ahead`) and this worker solves them while the
engine works through the first ones; the engine then takes each result for exactly the speed it
computes itself, or solves inline when the result is not there (yet). The worker builds its own
RotorModel from the same config text and must give the same bits: that is checked at start-up on
probe speeds, and the worker is not used otherwise. So states are bit-identical with or without it.

Protocol over the worker's stdin/stdout (little endian): the parent sends the config text
(u64 length + UTF-8), the worker answers ``b"OK"`` or ``b"ER"`` + u64 length + message; then the
parent sends requests ``b"R"`` + (u32 count, u64 first sequence number, count x f64 speed), solved
in order after those before, and ``b"C"`` + u64 sequence number when it solved up to there itself
(the worker skips those); the worker answers ``(u64 sequence number, u32 m, m x complex128)``,
m = 0 where the model does not apply. The worker exits when its stdin closes (its parent ended,
even by SIGKILL).
"""

from __future__ import annotations

import contextlib
import os
import select
import struct
import subprocess
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence

import numpy as np

_U64 = struct.Struct("<Q")
_REQUEST = struct.Struct("<IQ")  # after b"R"
_RESULT = struct.Struct("<QI")
#: Speeds requested and not taken yet, at most (beyond, the caller solves inline).
MAX_PENDING = 512
#: Longest wait for a result not there yet (s); then the caller solves it inline and the worker skips it.
WAIT_S = 0.002
#: While waiting, ``idle`` is called this often (s) at most.
IDLE_PERIOD_S = 0.0001
START_TIMEOUT_S = 60.0


class LookaheadError(RuntimeError):
    """The worker could not be started or does not give the caller's bits."""


class Lookahead:
    """Client of one worker process. Every method is cheap and never raises after start-up.

    Args:
        config_text: the YAML text of the config the caller's model was built from.
        solve: the caller's own ``speed -> eigenvalues`` (used to check the worker on ``probe_speeds``).
        probe_speeds: speeds (rad/s) where the model applies; the worker must match ``solve`` bit for bit.
    """

    def __init__(self, config_text: str, solve: Callable[[float], np.ndarray], probe_speeds: Sequence[float]) -> None:
        self._proc = subprocess.Popen(  # our own module, argument list, no shell
            [sys.executable, "-m", "rotor_monitor.engine.lookahead"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
        )
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._out = self._proc.stdin.fileno()
        self._in = self._proc.stdout.fileno()
        self._buffer = bytearray()
        self._pending: deque[tuple[int, float]] = deque()  # (sequence number, speed), oldest first
        self._pending_speeds: dict[float, int] = {}  # speed -> how many times in _pending
        self._results: dict[int, np.ndarray | None] = {}
        self._next_seq = 1
        self._consumed = 0  # results up to this sequence number are no longer wanted
        self.alive = True
        self.requested = 0
        self.hits = 0
        self.misses = 0
        try:
            text = config_text.encode("utf-8")
            _write_all(self._out, _U64.pack(len(text)) + text)
            self._check_ready()
            os.set_blocking(self._in, False)
            os.set_blocking(self._out, False)
            self._probe(solve, probe_speeds)
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ start-up

    def _check_ready(self) -> None:
        tag = self._read_blocking(2)
        if tag == b"OK":
            return
        if tag == b"ER":
            (n,) = _U64.unpack(self._read_blocking(8))
            raise LookaheadError(f"lookahead worker: {self._read_blocking(n).decode('utf-8', 'replace')}")
        raise LookaheadError(f"lookahead worker did not start (answered {tag!r})")

    def _read_blocking(self, n: int) -> bytes:
        data = bytearray()
        deadline = time.monotonic() + START_TIMEOUT_S
        while len(data) < n:
            ready, _, _ = select.select([self._in], [], [], max(deadline - time.monotonic(), 0.0))
            if not ready:
                raise LookaheadError(f"lookahead worker: no answer in {START_TIMEOUT_S:g} s")
            chunk = os.read(self._in, n - len(data))
            if not chunk:
                raise LookaheadError("lookahead worker ended during start-up")
            data += chunk
        return bytes(data)

    def _probe(self, solve: Callable[[float], np.ndarray], speeds: Sequence[float]) -> None:
        speeds = [float(s) for s in speeds]
        self.request(speeds)
        for speed in speeds:
            theirs = self.take(speed, wait_s=START_TIMEOUT_S)
            mine = solve(speed)
            if theirs is None or theirs.shape != mine.shape or theirs.tobytes() != mine.tobytes():
                raise LookaheadError(f"lookahead worker gives other bits than this process at {speed!r} rad/s")
        self.requested = self.hits = self.misses = 0

    # ------------------------------------------------------------------ use

    @property
    def pending(self) -> int:
        return len(self._pending)

    def request(self, speeds: Sequence[float]) -> int:
        """Have the worker solve at these speeds (rad/s), in this order after those requested before
        and not taken yet; return how many were sent."""
        if not self.alive:
            return 0
        todo = [float(s) for s in speeds][: max(MAX_PENDING - len(self._pending), 0)]
        if not todo:
            return 0
        first = self._next_seq
        frame = b"R" + _REQUEST.pack(len(todo), first) + np.asarray(todo, dtype="<f8").tobytes()
        if not self._send(frame):
            return 0
        counts = self._pending_speeds
        for k, speed in enumerate(todo):
            self._pending.append((first + k, speed))
            counts[speed] = counts.get(speed, 0) + 1
        self._next_seq = first + len(todo)
        self.requested += len(todo)
        return len(todo)

    def take(self, speed: float, wait_s: float = WAIT_S, idle: Callable[[], object] | None = None) -> np.ndarray | None:
        """The eigenvalues at exactly ``speed`` if they were requested, waiting at most ``wait_s``
        (calling ``idle`` now and then meanwhile, which may request more).

        None when not requested, not there in time, or where the model does not apply (the caller
        then solves inline, and gets the proper error). Requests older than ``speed`` are dropped.
        """
        counts = self._pending_speeds
        if not counts.get(speed):
            return None
        seq = 0
        while self._pending:
            seq, old = self._pending.popleft()
            left = counts[old] - 1
            if left:
                counts[old] = left
            else:
                del counts[old]
            if old == speed:
                break
        self._consumed = seq - 1  # this one is still wanted, the older ones not
        self._pump()
        if seq not in self._results and self.alive:
            deadline = time.monotonic() + wait_s
            while seq not in self._results and self.alive:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                select.select([self._in], [], [], min(left, IDLE_PERIOD_S) if idle is not None else left)
                self._pump()
                if idle is not None and seq not in self._results:
                    idle()
        self._consumed = seq
        result = self._results.pop(seq, None)
        for old in [k for k in self._results if k <= seq]:
            del self._results[old]
        if result is None:
            self.misses += 1
            if self._pending and self.alive:  # the caller solves this one: the worker moves past it
                self._send(b"C" + _U64.pack(seq))
        else:
            self.hits += 1
        return result

    def _send(self, frame: bytes) -> bool:
        """Write a whole frame to the worker; while its pipe is full, read its results meanwhile (so
        neither side can wait on the other for ever). False if the worker is gone."""
        view = memoryview(frame)
        while view and self.alive:
            try:
                view = view[os.write(self._out, view) :]
            except BlockingIOError:
                readable, _, _ = select.select([self._in], [self._out], [], 1.0)
                if readable:
                    self._pump()
            except OSError:
                self._die()
        return self.alive

    def _pump(self) -> None:
        """Read every result the worker has written so far; keep those still wanted."""
        if not self.alive:
            return
        while True:
            try:
                chunk = os.read(self._in, 1 << 16)
            except BlockingIOError:
                break
            except OSError:
                self._die()
                break
            if not chunk:
                self._die()
                break
            self._buffer += chunk
        buf = self._buffer
        pos = 0
        while len(buf) - pos >= _RESULT.size:
            seq, m = _RESULT.unpack_from(buf, pos)
            end = pos + _RESULT.size + 16 * m
            if len(buf) < end:
                break
            if seq > self._consumed:
                values = np.frombuffer(bytes(buf[pos + _RESULT.size : end]), dtype="<c16") if m else None
                self._results[seq] = values
            pos = end
        del buf[:pos]

    def _die(self) -> None:
        self.alive = False
        self._pending.clear()
        self._pending_speeds.clear()

    def close(self) -> None:
        """Stop the worker (idempotent)."""
        self._die()
        proc = self._proc
        for stream in (proc.stdin, proc.stdout):
            with contextlib.suppress(OSError):
                if stream is not None:
                    stream.close()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        try:
            n = os.write(fd, view)
        except BlockingIOError:
            select.select([], [fd], [], 1.0)
            continue
        view = view[n:]


# ---------------------------------------------------------------------- the worker


def _read_exact(fd: int, n: int) -> bytes | None:
    data = bytearray()
    while len(data) < n:
        chunk = os.read(fd, n - len(data))
        if not chunk:
            return None
        data += chunk
    return bytes(data)


class _Requests:
    """The worker's side of the stream: frames read from the parent, the speeds still to solve."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buffer = bytearray()
        self.todo: deque[tuple[int, float]] = deque()
        self.closed = False

    def read(self, block: bool) -> None:
        """Take in what the parent sent (waiting for something when ``block``); sets ``closed`` at EOF."""
        if not block and not select.select([self.fd], [], [], 0.0)[0]:
            return
        chunk = os.read(self.fd, 1 << 16)
        if not chunk:
            self.closed = True
            return
        self.buffer += chunk
        self._parse()

    def _parse(self) -> None:
        buf, pos = self.buffer, 0
        while pos < len(buf):
            kind = buf[pos : pos + 1]
            if kind == b"C":
                if len(buf) - pos < 9:
                    break
                (upto,) = _U64.unpack_from(buf, pos + 1)
                while self.todo and self.todo[0][0] <= upto:
                    self.todo.popleft()
                pos += 9
            elif kind == b"R":
                if len(buf) - pos < 1 + _REQUEST.size:
                    break
                count, first = _REQUEST.unpack_from(buf, pos + 1)
                end = pos + 1 + _REQUEST.size + 8 * count
                if len(buf) < end:
                    break
                speeds = np.frombuffer(bytes(buf[pos + 1 + _REQUEST.size : end]), dtype="<f8").tolist()
                self.todo.extend((first + k, v) for k, v in enumerate(speeds))
                pos = end
            else:
                raise ValueError(f"lookahead worker: unknown frame {kind!r}")
        del buf[:pos]


def serve(fd_in: int, fd_out: int) -> int:
    """The worker: build the model from the config text on ``fd_in``, then answer requests until EOF."""
    from rotor_monitor.config import parse_config_text
    from rotor_monitor.engine.engine import eigenvalues_at
    from rotor_monitor.errors import RotorMonitorError
    from rotor_monitor.physics.rotor import RotorModel

    head = _read_exact(fd_in, 8)
    if head is None:
        return 0
    text = _read_exact(fd_in, _U64.unpack(head)[0])
    if text is None:
        return 0
    try:
        model = RotorModel.from_config(parse_config_text(text.decode("utf-8"), "<lookahead>").rotor)
    except (RotorMonitorError, ArithmeticError, ValueError, UnicodeDecodeError) as exc:
        message = str(exc).encode("utf-8")
        _write_all(fd_out, b"ER" + _U64.pack(len(message)) + message)
        return 1
    _write_all(fd_out, b"OK")
    requests = _Requests(fd_in)
    while not requests.closed:
        requests.read(block=not requests.todo)  # news first: a skip or a new request
        if not requests.todo:
            continue
        seq, speed = requests.todo.popleft()
        try:
            values = eigenvalues_at(model, speed).astype("<c16", copy=False)
        except (RotorMonitorError, ArithmeticError, ValueError, np.linalg.LinAlgError):
            values = np.zeros(0, dtype="<c16")
        try:
            _write_all(fd_out, _RESULT.pack(seq, values.size) + values.tobytes())
        except BrokenPipeError:
            return 0
    return 0


if __name__ == "__main__":
    import signal

    # Ctrl-C reaches the whole process group: the parent shuts down and closes the pipe, which ends this.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The results go to the pipe the parent reads; anything printed by accident goes to stderr instead.
    results_fd = os.dup(sys.stdout.fileno())
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    sys.exit(serve(sys.stdin.fileno(), results_fd))
