"""The engine's lookahead worker: a real second process, the same bits, never in the way.

Checked against the engine itself: states fed in batches with the worker solving ahead are the
same bytes (pickled) as states of an engine without it, on a stream with every kind of bad and
awkward sample; the worker's eigenvalues equal the in-process ones bit for bit; a dead or wrong
worker leaves the engine solving inline.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.engine import lookahead as lookahead_mod
from rotor_monitor.engine.engine import MonitorEngine, eigenvalues_at
from rotor_monitor.engine.lookahead import Lookahead, LookaheadError

NS = 1_000_000_000


@pytest.fixture(scope="module")
def config():
    return load_config(default_config_path())


def _stream(n: int, seed: int = 3) -> list[tuple[object, object]]:
    """A run-up at 1 kHz with noise, slow roll at the start, and bad samples of every kind."""
    rng = np.random.default_rng(seed)
    speeds = np.concatenate([np.linspace(0.0, 2.0, n // 10), np.linspace(100.0, 220.0, n - n // 10)])
    speeds = speeds + rng.normal(0.0, 0.2, n)
    out: list[tuple[object, object]] = []
    stamp = NS
    for k, speed in enumerate(speeds.tolist()):
        stamp += 1_000_000
        if k % 97 == 5:
            out.append((stamp, math.nan))  # rejected: NaN
        if k % 89 == 7:
            out.append((stamp - 5_000_000, speed))  # rejected: time backwards
        if k % 83 == 9:
            out.append((stamp, speed))
            out.append((stamp, speed))  # rejected: duplicate stamp
            continue
        if k == n // 2:
            stamp += 5 * NS  # a gap beyond the stale timeout: STALE, then a filter restart
        if k % 101 == 11:
            out.append((stamp, 1e9))  # rejected: over range
        out.append((stamp, speed))
    return out


def _batched(engine: MonitorEngine, samples: list, sizes: list[int]) -> list:
    states, i, j = [], 0, 0
    while i < len(samples):
        batch = samples[i : i + sizes[j % len(sizes)]]
        engine.solve_ahead(batch, skip=1 if j % 2 else 0)
        states.extend(engine.process(*s) for s in batch)
        i += len(batch)
        j += 1
    return states


def test_worker_gives_the_same_bits_as_this_process(config) -> None:
    engine = MonitorEngine(config)
    speeds = np.linspace(20.0, 260.0, 200).tolist()
    ahead = Lookahead(config.source_text, lambda s: eigenvalues_at(engine.model, s), speeds[:2])
    try:
        assert ahead.request(speeds) == len(speeds)
        for speed in speeds:
            theirs = ahead.take(speed, wait_s=30.0)
            mine = eigenvalues_at(engine.model, speed)
            assert theirs is not None
            assert theirs.tobytes() == mine.tobytes()
        assert ahead.hits == len(speeds) and ahead.misses == 0
    finally:
        ahead.close()
    assert ahead._proc.poll() is not None  # the worker ended with its pipe


def test_states_with_lookahead_are_bit_identical(config) -> None:
    samples = _stream(3000)
    plain = MonitorEngine(config)
    expected = [plain.process(*s) for s in samples]
    engine = MonitorEngine(config)
    assert engine.start_lookahead() == ""
    try:
        got = _batched(engine, samples, [1, 2, 7, 3, 40, 1, 1, 5])
        counts = engine.lookahead_counts()
    finally:
        engine.close()
    assert len(got) == len(expected)
    assert all(pickle.dumps(a) == pickle.dumps(b) for a, b in zip(expected, got))
    # The worker did the solving for most samples of a batch: the test would notice it unused.
    assert counts["hits"] > 1000, counts
    assert sum(1 for s in expected if getattr(s, "model_applies", False)) > 2000


def test_predicted_speeds_are_the_speeds_process_solves_at(config) -> None:
    samples = _stream(1500, seed=5)
    engine = MonitorEngine(config)
    predicted = engine.predicted_speeds(samples)
    solved = []
    for k, sample in enumerate(samples):
        state = engine.process(*sample)
        if getattr(state, "model_applies", False):
            solved.append((k, state.speed_filtered_rad_s))
    assert predicted == solved
    # ... and predicting changes nothing: an engine asked to predict before every sample agrees throughout.
    other, fresh = MonitorEngine(config), MonitorEngine(config)
    for k, sample in enumerate(samples[:400]):
        other.predicted_speeds(samples[k : k + 20])
        assert pickle.dumps(other.process(*sample)) == pickle.dumps(fresh.process(*sample))


def test_a_dead_worker_leaves_the_engine_solving_inline(config) -> None:
    samples = _stream(800, seed=7)
    plain = MonitorEngine(config)
    expected = [plain.process(*s) for s in samples]
    engine = MonitorEngine(config)
    assert engine.start_lookahead() == ""
    try:
        got = _batched(engine, samples[:300], [6])
        engine._lookahead._proc.kill()
        engine._lookahead._proc.wait(10)
        got += _batched(engine, samples[300:], [6])
        assert not engine.lookahead_alive
    finally:
        engine.close()
    assert all(pickle.dumps(a) == pickle.dumps(b) for a, b in zip(expected, got))


def test_a_worker_with_other_bits_is_refused(config) -> None:
    engine = MonitorEngine(config)

    def off_by_one_ulp(speed: float) -> np.ndarray:
        values = eigenvalues_at(engine.model, speed)
        return values.real.view(np.int64).__add__(1).view(np.float64) + 1j * values.imag

    with pytest.raises(LookaheadError, match="other bits"):
        Lookahead(config.source_text, off_by_one_ulp, [150.0])


def test_no_worker_without_config_text(config) -> None:
    from dataclasses import replace

    engine = MonitorEngine(replace(config, source_text=""))
    assert "source text" in engine.start_lookahead()
    assert not engine.lookahead_alive
    assert engine.solve_ahead([(NS, 150.0), (NS + 1, 150.0)]) == 0
    assert isinstance(engine.process(NS, 150.0).speed_filtered_rad_s, float)


def test_a_bad_config_text_is_a_clear_error(config) -> None:
    with pytest.raises(LookaheadError, match=r"lookahead worker: .*rotor"):
        Lookahead("rotor: 3\n", lambda s: np.zeros(0), [])


def test_requests_beyond_the_bound_are_solved_inline(config) -> None:
    engine = MonitorEngine(config)
    assert engine.start_lookahead() == ""
    try:
        n = lookahead_mod.MAX_PENDING + 50
        samples = [(NS + k * 1_000_000, 150.0 + 1e-3 * k) for k in range(n)]
        assert engine.solve_ahead(samples) == lookahead_mod.MAX_PENDING
        plain = MonitorEngine(config)
        for sample in samples:
            assert pickle.dumps(engine.process(*sample)) == pickle.dumps(plain.process(*sample))
    finally:
        engine.close()


def test_an_engine_pickles_and_copies_without_its_worker(config) -> None:
    import copy

    engine = MonitorEngine(config)
    assert engine.start_lookahead() == ""
    try:
        clone = copy.deepcopy(engine)
        assert not clone.lookahead_alive
        assert engine.lookahead_alive
        assert pickle.loads(pickle.dumps(engine)).process(NS, 150.0).model_applies
    finally:
        engine.close()


def test_the_worker_ends_when_its_parent_is_killed(tmp_path) -> None:
    """SIGKILL of the process that started the worker (the node) closes the pipe: the worker exits."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = (
        "import sys, time\n"
        "from rotor_monitor.config import default_config_path, load_config\n"
        "from rotor_monitor.engine.engine import MonitorEngine\n"
        "engine = MonitorEngine(load_config(default_config_path()))\n"
        "assert engine.start_lookahead() == ''\n"
        "print(engine._lookahead._proc.pid, flush=True)\n"
        "time.sleep(600)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        worker = int(parent.stdout.readline())
        os.kill(worker, 0)  # alive
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            try:
                os.kill(worker, 0)
            except ProcessLookupError:
                return
            with open(f"/proc/{worker}/stat") as f:  # a zombie waiting for init counts as ended
                if f.read().rsplit(")", 1)[1].split()[0] == "Z":
                    return
            time.sleep(0.05)
        raise AssertionError(f"worker {worker} still running 20 s after its parent was killed")
    finally:
        if parent.poll() is None:
            parent.kill()
