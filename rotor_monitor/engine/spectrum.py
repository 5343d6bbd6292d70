"""Every root of the rotor's state matrix over a window of speed: interpolated, certified, cached.

Between two samples at 1 kHz the filtered speed moves by hundredths of a rad/s, and each root
lambda(Omega) of the state matrix is an analytic function of the speed as long as it stays simple.
So instead of an eigen-solve per sample the engine interpolates every root (Im > 0) on a speed
window: degree NODES - 1 in Chebyshev points of the first kind, from exact eigenvalues there. A
window is used only once it is certified: at its two ends and its centre (where the interpolation
error of Chebyshev points peaks) the interpolant agrees with exact eigenvalues to CHECK_RTOL; at the
two ends they come from labelled solves (eigenvectors, whirl, Campbell branch) and every root's whirl
and branch are the same at both, with at most one change of the Campbell grid speed the branches
are taken from in between; the roots are matched across the nodes unambiguously and stay apart. A
window that fails is split in two, down to MIN_LEVEL; where even that fails (a crossing, a label
change, slow roll) the engine solves that sample exactly.

Windows are dyadic: width 2^j rad/s, aligned to multiples of it, the level j chosen from the speed
alone (about WINDOW_REL of it). A window's content is therefore a function of the model and the
window only, never of the samples' history or timing: the node and its replay, fed the same
samples, give the same bits, whatever was cached when.

All roots are interpolated, not only those a state shows, so the least-damped mode over all modes
is followed at every sample: no mode can overtake it unseen. A sample where some root's real part
is within its window's error bound of zero (the sign of its damping not certain) is solved exactly.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from rotor_monitor.errors import ModelNotApplicable
from rotor_monitor.physics import campbell as campbell_mod
from rotor_monitor.physics.types import ModalSolution, Mode, Whirl, value_of

if TYPE_CHECKING:  # pragma: no cover
    from rotor_monitor.physics.campbell import CampbellResult
    from rotor_monitor.physics.rotor import RotorModel

#: Interpolation nodes per window (Chebyshev points of the first kind; degree NODES - 1).
NODES = 6
#: A window spans about this fraction of its speed (the largest power of 2 rad/s below it).
WINDOW_REL = 0.04
MAX_LEVEL = 3  # widest window 2^3 = 8 rad/s
MIN_LEVEL = -6  # narrowest 2^-6 rad/s; below it the engine solves each sample exactly
#: Certified when, at the ends and the centre, |interpolated - exact| <= CHECK_RTOL |exact| for
#: every root, and the real parts agree to CHECK_RE_RTOL |Re| + CHECK_RTOL |exact| / 10.
CHECK_RTOL = 1e-11
CHECK_RE_RTOL = 1e-10
#: The error bound a window promises per root: SAFETY times the largest misfit seen at its checks,
#: at least the floor below (two LAPACK drivers disagree by ~1e-13 |lambda| on this model).
SAFETY = 10.0
ERROR_FLOOR_REL = 1e-13
#: Matching the roots of neighbouring nodes: nearest predicted root within this fraction of its
#: modulus, and less than half as far as the runner-up.
MATCH_RTOL = 0.02
#: Roots closer than this fraction of their modulus anywhere in a window: not certified there.
SEPARATION_RTOL = 1e-4
MAX_WINDOWS = 512  # cached windows (and failures); eviction only costs a rebuild
MAX_SOLUTIONS = 64  # cached labelled solves (window ends are shared by neighbours and levels)

_NODE_X = np.cos((2.0 * np.arange(NODES)[::-1] + 1.0) * np.pi / (2.0 * NODES))  # ascending in (-1, 1)
_FROM_VALUES = np.linalg.inv(np.polynomial.chebyshev.chebvander(_NODE_X, NODES - 1))  # coefficients = this @ values
_CHECK_X = (-1.0, 0.0, 1.0)
_TWO_PI = 2.0 * math.pi

try:  # numpy's own LAPACK gufunc behind np.linalg.eigvals, without the wrapper's checks (~10 us)
    from numpy.linalg import _umath_linalg

    def eigvals(a: np.ndarray) -> np.ndarray:
        """All eigenvalues (complex) of a finite real square matrix: LAPACK dgeev, as np.linalg.eigvals."""
        return _umath_linalg.eigvals(a, signature="d->D")

except ImportError:  # pragma: no cover - another numpy layout

    def eigvals(a: np.ndarray) -> np.ndarray:
        """All eigenvalues (complex) of a finite real square matrix: LAPACK dgeev, as np.linalg.eigvals."""
        return np.asarray(np.linalg.eigvals(a), dtype=complex)


class Roots:
    """The modes (roots with Im > 0) at one speed as arrays, with their whirl and branch labels.

    The hot path works on these arrays; Mode objects are built only for the few modes a state
    carries (nearest the order lines, least damped, weakest excitable).
    """

    __slots__ = ("branches", "forward", "indices", "roots", "whirls")

    def __init__(
        self,
        indices: np.ndarray,
        roots: np.ndarray,
        whirls: tuple[Whirl, ...],
        branches: tuple[int, ...],
        forward: np.ndarray | None = None,
    ) -> None:
        self.indices = indices  # position of each root among the sorted eigenvalues of its labelled solve
        self.roots = roots
        self.whirls = whirls
        self.branches = branches
        if forward is None:
            forward = np.fromiter((w is Whirl.FORWARD for w in whirls), dtype=bool, count=len(whirls))
        self.forward = forward  # whirl is FORWARD, per root

    @classmethod
    def of_solution(cls, solution: ModalSolution) -> Roots:
        """The modes of a labelled full solve."""
        modes = solution.modes
        indices = np.array([m.index for m in modes], dtype=np.intp)
        return cls(
            indices,
            solution.eigenvalues[indices],
            tuple(m.whirl for m in modes),
            tuple(m.branch for m in modes),
        )

    def modes(self, picks: list[int]) -> list[Mode]:
        """Mode objects for the roots at positions ``picks`` (scalar math: a state needs a handful)."""
        out = []
        roots, indices, whirls, branches = self.roots, self.indices, self.whirls, self.branches
        for k in picks:
            lam = complex(roots[k])
            re, im = lam.real, lam.imag
            out.append(
                value_of(
                    Mode,
                    index=int(indices[k]),
                    eigenvalue=lam,
                    frequency_rad_s=im,
                    damping_ratio=-re / abs(lam),
                    log_decrement=-_TWO_PI * re / im,
                    whirl=whirls[k],
                    branch=int(branches[k]),
                )
            )
        return out


class Window:
    """A certified window [low, high) of speed (rad/s): every root as a Chebyshev series in speed."""

    __slots__ = ("bound", "coefficients", "half", "high", "labels", "low", "mid")

    def __init__(self, low: float, high: float, coefficients: np.ndarray, labels: Roots, bound: np.ndarray) -> None:
        self.low = low
        self.high = high
        self.mid = 0.5 * (low + high)
        self.half = 0.5 * (high - low)
        self.coefficients = coefficients  # (NODES, m): root r at x is sum_k T_k(x) coefficients[k, r]
        self.labels = labels  # indices, whirls, branches (and the roots at the low end)
        self.bound = bound  # (m,) certified absolute error of each interpolated root

    def values(self, speed: float) -> np.ndarray:
        """Every root (Im > 0) at this speed, in the order of the labels."""
        x = (speed - self.mid) / self.half
        t = [1.0, x]
        two_x = 2.0 * x
        for _ in range(NODES - 2):
            t.append(two_x * t[-1] - t[-2])
        return np.array(t) @ self.coefficients

    def roots(self, speed: float) -> Roots | None:
        """The labelled roots at this speed; None where a root's damping sign is not certain."""
        values = self.values(speed)
        if (np.abs(values.real) <= self.bound).any():
            return None
        labels = self.labels
        return Roots(labels.indices, values, labels.whirls, labels.branches, labels.forward)


class Spectrum:
    """The certified windows of one rotor model, built on demand and cached (see the module doc)."""

    def __init__(self, model: RotorModel, campbell: CampbellResult, min_speed_rad_s: float) -> None:
        self.model = model
        self.campbell = campbell
        self.min_speed_rad_s = float(min_speed_rad_s)
        self._windows: OrderedDict[tuple[int, int], Window | None] = OrderedDict()
        self._solutions: OrderedDict[float, ModalSolution | None] = OrderedDict()
        grid = np.asarray(campbell.speeds_rad_s, dtype=float)[
            [k for k, s in enumerate(campbell.model_solutions) if s is not None]
        ]
        # where the nearest Campbell grid speed (hence the branch reference) changes
        self._switches = 0.5 * (grid[1:] + grid[:-1])
        self.counts = {"windows": 0, "failed": 0, "solves": 0, "labelled": 0}

    # ------------------------------------------------------------------ per sample

    def roots_at(self, speed: float) -> Roots | None:
        """The labelled roots at this speed from a certified window, or None (solve it exactly)."""
        level = min(max(math.frexp(WINDOW_REL * speed)[1] - 1, MIN_LEVEL), MAX_LEVEL)
        windows = self._windows
        while level >= MIN_LEVEL:
            width = math.ldexp(1.0, level)
            key = (level, math.floor(speed / width))
            if key in windows:
                window = windows[key]
            else:
                low = key[1] * width
                window = self._build(low, low + width)
                windows[key] = window
                if len(windows) > MAX_WINDOWS:
                    windows.popitem(last=False)
            if window is not None:
                return window.roots(speed)
            level -= 1
        return None

    # ------------------------------------------------------------------ building

    def _labelled(self, speed: float) -> ModalSolution | None:
        """The full solve at this speed with Campbell branch ids (cached); None where it does not apply."""
        solutions = self._solutions
        if speed in solutions:
            return solutions[speed]
        try:
            solution: ModalSolution | None = campbell_mod.assign_branches(self.campbell, self.model.solve(speed))
        except ModelNotApplicable:
            solution = None
        self.counts["labelled"] += 1
        solutions[speed] = solution
        if len(solutions) > MAX_SOLUTIONS:
            solutions.popitem(last=False)
        return solution

    def _eigenvalues(self, speed: float) -> np.ndarray:
        self.counts["solves"] += 1
        return eigvals(self.model.state_matrix(speed))

    def _build(self, low: float, high: float) -> Window | None:
        """The window [low, high) if it can be certified, else None."""
        if low < self.min_speed_rad_s or low <= 0.0 or not math.isfinite(high):
            return None
        inside = np.count_nonzero((self._switches > low) & (self._switches < high))
        window = None
        if inside <= 1:  # labels equal at both ends and the centre then hold in between
            try:
                window = self._certify(low, high)
            except ModelNotApplicable:
                window = None
        self.counts["windows" if window is not None else "failed"] += 1
        return window

    def _certify(self, low: float, high: float) -> Window | None:
        mid, half = 0.5 * (low + high), 0.5 * (high - low)
        ends = [self._labelled(low), self._labelled(high)]
        if ends[0] is None or ends[1] is None:
            return None
        first = Roots.of_solution(ends[0])
        m = first.roots.size
        real_count = len(ends[0].overdamped)
        # in ascending speed: the low end, the nodes with the centre among them, the high end
        speeds = [mid + half * x for x in _NODE_X]
        speeds.insert(NODES // 2, mid)
        track = _Track(low, first.roots)
        values = []
        for speed in speeds:
            roots = _positive(self._eigenvalues(speed), m, real_count)
            matched = track.follow(speed, roots) if roots is not None else None
            if matched is None:
                return None
            values.append(matched)
        centre = values.pop(NODES // 2)
        last = Roots.of_solution(ends[1])
        if len(ends[1].overdamped) != real_count:
            return None
        order = track.permutation(high, last.roots)
        if order is None:
            return None
        if [last.whirls[k] for k in order] != list(first.whirls) or [last.branches[k] for k in order] != list(
            first.branches
        ):
            return None  # a label changes inside the window
        checks = [first.roots, centre, last.roots[order]]
        if track.closest < SEPARATION_RTOL:
            return None
        coefficients = _FROM_VALUES @ np.array(values)  # (NODES, m)
        misfit = np.zeros(m)
        for x, exact in zip(_CHECK_X, checks):
            t = np.polynomial.chebyshev.chebvander(np.array([x]), NODES - 1)[0]
            interpolated = t @ coefficients
            size = np.abs(exact)
            error = np.abs(interpolated - exact)
            if (error > CHECK_RTOL * size).any():
                return None
            re_error = np.abs(interpolated.real - exact.real)
            if (re_error > CHECK_RE_RTOL * np.abs(exact.real) + 0.1 * CHECK_RTOL * size).any():
                return None
            misfit = np.maximum(misfit, error / size)
        scale = np.max([np.abs(c) for c in checks], axis=0)
        bound = np.maximum(SAFETY * misfit, ERROR_FLOOR_REL) * scale
        bound.setflags(write=False)
        coefficients.setflags(write=False)
        return Window(low, high, coefficients, first, bound)


def _positive(eigenvalues: np.ndarray, m: int, real_count: int) -> np.ndarray | None:
    """The roots with Im > 0, if there are ``m`` of them and ``real_count`` real ones (else None)."""
    pos = eigenvalues[eigenvalues.imag > 0]
    if pos.size != m or eigenvalues.size - 2 * m != real_count:
        return None
    return pos


class _Track:
    """Roots followed along increasing speed, by nearest predicted root (clear-cut or nothing)."""

    def __init__(self, speed: float, roots: np.ndarray) -> None:
        self.points: list[tuple[float, np.ndarray]] = [(speed, roots)]
        self.closest = _closest(roots)

    def _predicted(self, speed: float) -> np.ndarray:
        """Where the roots go at this speed: Lagrange extrapolation through the last (up to) three points."""
        points = self.points[-3:]
        if len(points) == 1:
            return points[0][1]
        out = np.zeros_like(points[0][1])
        for i, (si, ri) in enumerate(points):
            weight = 1.0
            for j, (sj, _) in enumerate(points):
                if j != i:
                    weight *= (speed - sj) / (si - sj)
            out += weight * ri
        return out

    def permutation(self, speed: float, values: np.ndarray) -> list[int] | None:
        """Position in ``values`` of each followed root (and follow them there), or None if not clear-cut."""
        order = _match(values, self._predicted(speed))
        if order is None:
            return None
        matched = values[order]
        self.closest = min(self.closest, _closest(matched))
        self.points.append((speed, matched))
        return order

    def follow(self, speed: float, values: np.ndarray) -> np.ndarray | None:
        """The values in the order of the followed roots, or None if not clear-cut."""
        order = self.permutation(speed, values)
        return None if order is None else values[order]


def _closest(roots: np.ndarray) -> float:
    """The smallest distance between two roots, relative to the smaller modulus (inf for one root)."""
    if roots.size < 2:
        return math.inf
    d = np.abs(np.subtract.outer(roots, roots))
    np.fill_diagonal(d, np.inf)
    return float((d.min(axis=1) / np.abs(roots)).min())


def _match(values: np.ndarray, target: np.ndarray) -> list[int] | None:
    """For each target root the position of its value: unique nearest, within MATCH_RTOL of its
    modulus, and less than half as far as the runner-up; None when it is not clear-cut."""
    m = target.size
    if values.size != m:
        return None
    if m == 0:
        return []
    cost = np.abs(np.subtract.outer(target, values)) / np.abs(target)[:, None]
    best = cost.argmin(axis=1)
    if m > 1 and np.bincount(best, minlength=m).max() > 1:
        return None
    rows = np.arange(m)
    matched = cost[rows, best]
    if matched.max() > MATCH_RTOL:
        return None
    if m > 1:
        cost[rows, best] = np.inf
        if (matched > 0.5 * cost.min(axis=1)).any():
            return None
    return best.tolist()


__all__: Sequence[str] = ("Roots", "Spectrum", "Window", "eigvals")
