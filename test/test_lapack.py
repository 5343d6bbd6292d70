"""rotor_monitor.physics.lapack: dgeev through ctypes equals numpy's eigvals bit for bit, without the GIL."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.physics import lapack
from rotor_monitor.physics.rotor import RotorModel

pytestmark = pytest.mark.skipif(not lapack.available(), reason="numpy's bundled OpenBLAS not found")


@pytest.fixture(scope="module")
def model() -> RotorModel:
    return RotorModel.from_config(load_config(default_config_path()).rotor)


def test_state_matrices_bit_identical_to_numpy(model):
    for speed in np.linspace(0.5, 400.0, 120):
        a = model.state_matrix(float(speed))
        assert np.array_equal(lapack.eigvals(a), np.asarray(np.linalg.eigvals(a), dtype=complex))


@pytest.mark.parametrize("n", [1, 2, 3, 7, 48, 101])
def test_random_matrices_bit_identical_to_numpy(n):
    rng = np.random.default_rng(n)
    for _ in range(4):
        a = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 3)
        assert np.array_equal(lapack.eigvals(a), np.asarray(np.linalg.eigvals(a), dtype=complex))


def test_known_spectrum_and_fallbacks():
    # a rotation by 90 degrees and a diagonal: +-i and 2, 3 exactly
    rot = np.array([[0.0, -1.0, 0, 0], [1.0, 0.0, 0, 0], [0, 0, 2.0, 0], [0, 0, 0, 3.0]])
    assert sorted(lapack.eigvals(rot).tolist(), key=lambda z: (z.real, z.imag)) == [-1j, 1j, 2, 3]
    assert lapack.eigvals(np.zeros((0, 0))).size == 0
    f32 = np.eye(3, dtype=np.float32) * 2  # not float64: numpy's own path
    assert np.array_equal(lapack.eigvals(f32), np.full(3, 2.0 + 0j))


def test_threads_get_the_same_answers_and_the_gil_is_free(model):
    """Two threads at once give each the single-thread answer; a pure-Python loop runs meanwhile."""
    mats = [model.state_matrix(float(s)) for s in np.linspace(20.0, 300.0, 40)]
    expected = [np.asarray(np.linalg.eigvals(a), dtype=complex) for a in mats]
    results: dict[int, list[np.ndarray]] = {}

    def work(k: int) -> None:
        results[k] = [lapack.eigvals(a) for a in mats for _ in range(3)][::3]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        assert all(np.array_equal(x, y) for x, y in zip(results[k], expected))

    # GIL: while this thread solves, another thread's Python loop keeps most of its pace
    stop = threading.Event()
    counts = []

    def spin() -> None:
        c = 0
        while not stop.is_set():
            c += 1
        counts.append(c)

    def paced(solving: bool) -> int:
        stop.clear()
        t = threading.Thread(target=spin)
        t.start()
        end = time.perf_counter() + 0.4
        while time.perf_counter() < end:
            if solving:
                lapack.eigvals(mats[0])
            else:
                time.sleep(0.001)
        stop.set()
        t.join()
        return counts.pop()

    idle, busy = paced(False), paced(True)
    # with the GIL held by dgeev the loop would get about half its idle pace (or less); numpy's
    # eigvals on one matrix gives about 0.4-0.5 here. Allow a loaded machine some slack.
    assert busy > 0.6 * idle, (busy, idle)
