"""MonitorEngine.prefetch: solving ahead in a thread never changes a state (bit for bit)."""

from __future__ import annotations

import math
import pickle

import pytest

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.engine.engine import MonitorEngine
from test.engine_helpers import chain, ramp


@pytest.fixture(scope="module")
def config():
    return load_config(default_config_path())


def samples() -> list[tuple[int, float]]:
    """Standstill, slow roll, a noisy run-up through the 1x critical, bad samples, a stale gap, reverse."""
    base = chain(
        ramp(0.0, 0.5, 0.0, 0.1, rate_hz=200.0),
        ramp(0.5, 2.0, 0.1, 170.0, rate_hz=500.0, noise=0.2, seed=4),
        ramp(5.0, 5.6, 150.0, 160.0, rate_hz=500.0, noise=0.2, seed=5),  # after a 3 s gap: STALE, restart
    )
    out = list(base)
    out.insert(300, (out[299][0], 100.0))  # duplicate stamp
    out.insert(400, (out[398][0] - 5, 120.0))  # time going backwards
    out.insert(500, (out[499][0] + 1, math.nan))
    out.append((out[-1][0] + 2_000_000, -30.0))  # reverse rotation
    out.append((out[-1][0] + 2_000_000, 1e9))  # over range
    return out


@pytest.mark.parametrize("batch", [2, 7, 64])
def test_prefetch_gives_bit_identical_states(config, batch):
    plain = MonitorEngine(config)
    ahead = MonitorEngine(config, model=plain.model)
    data = samples()
    expected = [pickle.dumps(plain.process(t, w)) for t, w in data]
    got = []
    started = 0
    try:
        for i in range(0, len(data), batch):
            chunk = data[i : i + batch]
            started += ahead.prefetch(chunk[1:])  # as the node does with a backlog: the first inline
            got.extend(pickle.dumps(ahead.process(t, w)) for t, w in chunk)
    finally:
        ahead.close()
    assert started > 0.5 * len(data) * (batch - 1) / batch  # most samples were solved ahead
    assert got == expected


def test_expected_speeds_are_the_speeds_process_solves_at(config):
    engine = MonitorEngine(config)
    data = samples()
    predicted = engine.expected_speeds(data)
    solved = []
    original = engine._roots_at

    def spy(speed):
        solved.append(speed)
        return original(speed)

    engine._roots_at = spy  # type: ignore[method-assign]
    for (t, w), p in zip(data, predicted):
        before = len(solved)
        engine.process(t, w)
        if p is None:
            assert len(solved) == before
        else:
            assert solved[-1] == p and len(solved) == before + 1


def test_mispredicted_and_abandoned_prefetch_is_harmless(config):
    plain = MonitorEngine(config)
    ahead = MonitorEngine(config, model=plain.model)
    data = list(ramp(0.0, 1.0, 140.0, 160.0, rate_hz=200.0, noise=0.3, seed=9))
    ahead.prefetch([(t, w + 1.0) for t, w in data])  # speeds that never come
    ahead.prefetch(data[10:])  # the right ones, but the first 10 are never asked ahead
    try:
        for t, w in data:
            assert pickle.dumps(ahead.process(t, w)) == pickle.dumps(plain.process(t, w))
        clone = pickle.loads(pickle.dumps(ahead))  # no thread in a copy
        assert clone._worker is None and clone._ahead == {}
    finally:
        ahead.close()
    ahead.close()  # idempotent
    assert ahead.process(data[-1][0] + 5_000_000, 150.0) is not None  # still works, inline
