"""Batched grid solves (RotorModel.iter_solve / solve_many, modal.classify_many) and campbell(solve_many=).

The reference is the one-speed path (RotorModel.solve, modal.classify): the batch must give the same
bits (compared with ==, no tolerance), skip the same speeds for the same reasons, and give the same
result with one thread (serial) or two; a Campbell diagram on the batch must equal the one without.
"""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest

from rotor_monitor.config import load_config
from rotor_monitor.errors import ModelNotApplicable
from rotor_monitor.physics.campbell import campbell
from rotor_monitor.physics.elements import DiscElement, ShaftElement
from rotor_monitor.physics.modal import classify, classify_many
from rotor_monitor.physics.rotor import RotorModel
from rotor_monitor.physics.types import ModalSolution, Whirl
from test.rotor_helpers import linear_bearing


def iso(k: float) -> tuple:
    return ((k, 0.0), (0.0, k))


@pytest.fixture(scope="module")
def film_model(default_config_path) -> RotorModel:
    return RotorModel.from_config(load_config(default_config_path).rotor)


def _linear_variant(default_config_path, k: tuple, c: tuple) -> RotorModel:
    cfg = load_config(default_config_path)
    return RotorModel.from_config(cfg.rotor, bearings=[linear_bearing(b.node, k, c) for b in cfg.rotor.bearings])


def _damped_jeffcott() -> RotorModel:
    """Disc at mid-span on a near-massless shaft, heavily damped bearings: overdamped (real) roots."""
    els = [ShaftElement(0.3, 0.05, youngs_modulus_pa=2e14, density_kg_m3=1e-2) for _ in range(2)]
    c = iso(5e4)
    return RotorModel(
        els, [DiscElement(1, 10.0, 0.09, 0.18)], [linear_bearing(0, iso(1e5), c), linear_bearing(2, iso(1e5), c)]
    )


def assert_same_solution(got: ModalSolution, want: ModalSolution) -> None:
    """Bit-identical: arrays with == (and the same memory layout, which later reductions follow)."""
    assert got.speed_rad_s == want.speed_rad_s and type(got.speed_rad_s) is float
    for name in ("eigenvalues", "eigenvectors"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape and a.strides == b.strides, name
        assert np.array_equal(a, b), name
        assert not a.flags.writeable, name
    assert got.modes == want.modes
    assert got.overdamped == want.overdamped
    for m in (*got.modes, *got.overdamped):
        assert type(m.index) is int and type(m.eigenvalue) is complex and type(m.frequency_rad_s) is float
    assert [b.as_dict() for b in got.bearings] == [b.as_dict() for b in want.bearings]


def _reference(model: RotorModel, speeds: np.ndarray) -> list[tuple[ModalSolution | None, str]]:
    out: list[tuple[ModalSolution | None, str]] = []
    for s in speeds.tolist():
        try:
            out.append((model.solve(s), ""))
        except ModelNotApplicable as exc:
            out.append((None, str(exc)))
    return out


# --------------------------------------------------------------------------- RotorModel.solve_many


def test_stacked_numpy_eig_gives_the_single_call_bits(film_model) -> None:
    """The fact the batch path rests on (numpy's gufunc runs LAPACK dgeev matrix by matrix); if a
    numpy/OpenBLAS upgrade broke it, this test names the cause."""
    stack = np.stack([film_model.state_matrix(s) for s in (20.0, 120.0, 290.0)])
    values, vectors = np.linalg.eig(stack)
    for k in range(stack.shape[0]):
        w, v = np.linalg.eig(stack[k])
        assert np.array_equal(values[k], w) and np.array_equal(vectors[k], v)


@pytest.mark.parametrize("threads", [1, 2])
def test_film_rotor_batch_is_bit_identical_and_skips_slow_roll(film_model, threads: int) -> None:
    low = film_model.min_speed_rad_s()
    # Slow roll below the film's minimum speed (skipped), a chunk of nothing but skipped speeds
    # (chunk 4), odd chunk tails, and speeds across the whole range.
    speeds = np.concatenate([np.linspace(0.0, 0.9 * low, 6), np.linspace(1.1 * low, 300.0, 37)])
    want = _reference(film_model, speeds)
    assert sum(s is None for s, _ in want) == 6  # the test covers skips
    got = film_model.solve_many(speeds, threads=threads, chunk=4)
    assert len(got) == len(want)
    for (g, why_g), (w, why_w) in zip(got, want):
        assert why_g == why_w
        if w is None:
            assert g is None and why_g
        else:
            assert g is not None
            assert_same_solution(g, w)


def test_one_and_two_threads_and_chunk_sizes_agree(film_model) -> None:
    speeds = np.linspace(0.5, 300.0, 61)
    serial = film_model.solve_many(speeds, threads=1)
    for threads, chunk in ((2, 1), (2, 7), (2, 1000), (3, 5)):
        other = film_model.solve_many(speeds, threads=threads, chunk=chunk)
        for (a, why_a), (b, why_b) in zip(serial, other, strict=True):
            assert why_a == why_b
            assert a is not None and b is not None
            assert_same_solution(b, a)


@pytest.mark.parametrize(
    "kind",
    ["isotropic", "anisotropic", "jeffcott"],
)
def test_degenerate_planar_and_overdamped_roots_batch_as_single(default_config_path, kind: str) -> None:
    """Repeated roots (DEGENERATE at rest), straight orbits (PLANAR) and real roots take the same path."""
    if kind == "isotropic":
        model = _linear_variant(default_config_path, iso(2e7), iso(1e3))
    elif kind == "anisotropic":
        model = _linear_variant(default_config_path, ((1e7, 0.0), (0.0, 3e7)), iso(500.0))
    else:
        model = _damped_jeffcott()
    speeds = np.array([0.0, 1.0, 50.0, 100.0, 250.0])
    got = model.solve_many(speeds, threads=2, chunk=2)
    want = _reference(model, speeds)
    for (g, _), (w, _) in zip(got, want, strict=True):
        assert g is not None and w is not None
        assert_same_solution(g, w)
    rest = got[0][0]
    assert rest is not None
    if kind == "isotropic":
        assert all(m.whirl is Whirl.DEGENERATE for m in rest.modes)
    elif kind == "anisotropic":
        assert all(m.whirl is Whirl.PLANAR for m in rest.modes)
    else:
        assert rest.overdamped  # the check above covered real roots


def test_classify_many_matches_classify_on_all_real_roots() -> None:
    """numpy returns real arrays when every root is real: the stack path converts as classify does."""
    a = np.stack([np.diag(-np.arange(1.0, 9.0)), np.diag(-np.arange(2.0, 10.0)[::-1])])
    values, vectors = np.linalg.eig(a)
    assert values.dtype.kind == "f"
    got = classify_many([0.0, 1.0], values, vectors, 4, [(), ()])
    for j, sol in enumerate(got):
        assert_same_solution(sol, classify(float(j), values[j], vectors[j], 4))
        assert sol.modes == () and len(sol.overdamped) == 8


def test_bad_arguments_and_empty_input(film_model) -> None:
    with pytest.raises(ValueError, match="threads"):
        film_model.solve_many([100.0], threads=0)
    with pytest.raises(ValueError, match="threads"):  # at the call, not at the first next()
        film_model.iter_solve([100.0], threads=-1)
    with pytest.raises(ValueError, match="chunk"):
        film_model.solve_many([100.0], chunk=0)
    assert film_model.solve_many(np.zeros(0)) == []


def test_closing_the_iterator_early_stops_its_workers(film_model) -> None:
    before = threading.active_count()
    it = film_model.iter_solve(np.linspace(10.0, 300.0, 400), threads=2, chunk=5)
    first, why = next(it)
    assert first is not None and why == ""
    it.close()
    assert threading.active_count() == before


def test_a_bearing_error_in_the_batch_propagates_like_solve(film_model) -> None:
    """Only ModelNotApplicable means 'skip this speed'; anything else stops the batch."""
    with pytest.raises(ValueError):
        film_model.solve_many([100.0, float("nan")])
    with pytest.raises(ValueError):
        film_model.solve(float("nan"))


# --------------------------------------------------------------------------- campbell(solve_many=)


def _same_campbell(a, b) -> None:
    assert [c.as_dict() for c in a.critical_speeds] == [c.as_dict() for c in b.critical_speeds]
    assert a.stability_crossings == b.stability_crossings
    assert a.instability_onset_rad_s == b.instability_onset_rad_s
    assert a.skipped == b.skipped
    assert len(a.branches) == len(b.branches)
    for ba, bb in zip(a.branches, b.branches):
        assert ba.id == bb.id and ba.whirl == bb.whirl and ba.whirl_per_speed == bb.whirl_per_speed
        np.testing.assert_array_equal(ba.frequency_rad_s, bb.frequency_rad_s)
        np.testing.assert_array_equal(ba.damping_ratio, bb.damping_ratio)
    for name in ("grid_branch_ids", "grid_shapes_conj", "grid_eigenvalues"):
        for x, y in zip(getattr(a, name), getattr(b, name), strict=True):
            np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.min_damping_ratio, b.min_damping_ratio)
    np.testing.assert_array_equal(a.least_damped_branch, b.least_damped_branch)


def test_campbell_on_the_batch_equals_campbell_on_single_solves(film_model) -> None:
    speeds = np.linspace(0.0, 300.0, 120)  # the first speeds are below the film's minimum: skipped
    orders = (1.0, 2.0, 3.0)
    want = campbell(film_model.solve, speeds, orders, state_matrix=film_model.state_matrix)
    assert want.skipped and want.critical_speeds
    for threads in (1, 2):

        def many(s: np.ndarray, threads: int = threads):
            return film_model.iter_solve(s, threads=threads, chunk=16)

        got = campbell(film_model.solve, speeds, orders, state_matrix=film_model.state_matrix, solve_many=many)
        _same_campbell(got, want)
        for s_got, s_want in zip(got.solutions, want.solutions, strict=True):
            assert (s_got is None) == (s_want is None)
            if s_got is not None:
                assert_same_solution(s_got, s_want)
                assert [m.branch for m in s_got.modes] == [m.branch for m in s_want.modes]


def test_campbell_refuses_a_batch_of_the_wrong_length(film_model) -> None:
    speeds = np.linspace(50.0, 100.0, 5)
    with pytest.raises(ValueError, match="4 solutions for 5 speeds"):
        campbell(film_model.solve, speeds, solve_many=lambda s: film_model.solve_many(s[:-1]))
    with pytest.raises(ValueError, match="more solutions than the 5 speeds"):
        campbell(film_model.solve, speeds, solve_many=lambda s: film_model.solve_many(np.append(s, 101.0)))


class _BrokenAt:
    """A linear bearing whose stiffness is infinite at one speed: the eigen-solver refuses that matrix."""

    def __init__(self, bearing, bad_speed: float) -> None:
        self.inner, self.bad = bearing, bad_speed
        self.node, self.model = bearing.node, bearing.model

    def coefficients(self, speed_rad_s: float, static_load_n: np.ndarray):
        c = self.inner.coefficients(speed_rad_s, static_load_n)
        if speed_rad_s == self.bad:
            return dataclasses.replace(c, stiffness_n_m=np.full((2, 2), np.inf))
        return c

    def min_speed_rad_s(self, static_load_n: np.ndarray) -> float:
        return 0.0


@pytest.mark.parametrize("threads", [1, 2])
def test_an_eigen_solver_error_in_a_worker_reaches_the_caller(threads: int) -> None:
    els = [ShaftElement(0.3, 0.05) for _ in range(2)]
    bearings = [_BrokenAt(linear_bearing(0), 40.0), linear_bearing(2)]
    model = RotorModel(els, [DiscElement(1, 10.0, 0.09, 0.18)], bearings)
    before = threading.active_count()
    with np.errstate(invalid="ignore"):  # inf * 0 in the state matrix (both paths)
        with pytest.raises(np.linalg.LinAlgError):
            model.solve(40.0)
        with pytest.raises(np.linalg.LinAlgError):
            model.solve_many(np.arange(0.0, 100.0, 10.0), threads=threads, chunk=2)
    assert threading.active_count() == before
    assert model.solve_many([30.0], threads=threads)[0][0] is not None
