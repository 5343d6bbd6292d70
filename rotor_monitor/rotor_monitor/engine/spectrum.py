"""Every root of the rotor's state matrix over a window of speed: interpolated, certified, cached.

Between two samples at 1 kHz the filtered speed moves by hundredths of a rad/s, and each root
lambda(Omega) of the state matrix is an analytic function of the speed as long as it stays simple.
So instead of an eigen-solve per sample the engine interpolates every root (Im > 0) on a speed
window: degree NODES - 1 in Chebyshev points of the first kind, from exact eigenvalues there. A
window is used only once it is certified: at its two ends and its centre (where the interpolation
error of Chebyshev points peaks) the interpolant agrees with exact eigenvalues to CHECK_RTOL; at the
two ends they come from labelled solves (eigenvectors, whirl, Campbell branch) and every root's whirl
and branch are the same at both, with at most one change of the Campbell grid speed the branches
are taken from in between; the roots are matched across the nodes and stay apart. A
window that fails is split in two, down to MIN_LEVEL; where even that fails (a crossing, a label
change, slow roll) the engine solves that sample exactly.

Windows are dyadic: width 2^j rad/s, aligned to multiples of it, the level j chosen from the speed
alone (about WINDOW_REL of it). A window's content is therefore a function of the model and the
window only, never of the samples' history or timing: the node and its replay, fed the same
samples, give the same bits, whatever was cached when.

All roots are interpolated, not only those a state shows, so the least-damped mode over all modes
is followed at every sample: no mode can overtake it unseen. A sample where some root's real part
is within its window's error bound of zero (the sign of its damping not certain) is solved exactly.
The bearings' coefficients come from the same window (:class:`BearingFit`, certified to
BEARING_RTOL at the same checks; constant ones, as a linear bearing's, exactly as they are). No
window holds a speed where a bearing's coefficients are not smooth (a table bearing's speeds).

A build can also run in steps (:meth:`Spectrum.prepare`, :meth:`Spectrum.work`, about one solve
each), so that a caller with idle time (the node between samples) builds the next window before a
sample needs it; what is built is the same either way.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize

from rotor_monitor.errors import ModelNotApplicable
from rotor_monitor.physics import campbell as campbell_mod
from rotor_monitor.physics.modal import DEGENERATE_RTOL, modes_from_roots
from rotor_monitor.physics.types import BearingCoefficients, ModalSolution, Mode, Whirl, builder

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
#: Matching the roots of neighbouring nodes: each to a predicted root within this fraction of its
#: modulus (the assignment of least total distance).
MATCH_RTOL = 0.02
#: Roots closer than this fraction of their modulus anywhere in a window (a repeated root, whose whirl
#: the full solve calls degenerate): not certified there.
SEPARATION_RTOL = DEGENERATE_RTOL
MAX_WINDOWS = 512  # cached windows (and failures); eviction only costs a rebuild
MAX_SOLUTIONS = 64  # cached labelled solves (window ends are shared by neighbours and levels)

_NODE_X = np.cos((2.0 * np.arange(NODES)[::-1] + 1.0) * np.pi / (2.0 * NODES))  # ascending in (-1, 1)
_FROM_VALUES = np.linalg.inv(np.polynomial.chebyshev.chebvander(_NODE_X, NODES - 1))  # coefficients = this @ values
_CHECK_X = (-1.0, 0.0, 1.0)
_CHECK_T = np.polynomial.chebyshev.chebvander(np.array(_CHECK_X), NODES - 1)  # T_k at the checks, a row each


def _chebyshev_any(x: float) -> np.ndarray:
    """T_0(x) .. T_{NODES-1}(x) by the recurrence T_{k+1} = 2 x T_k - T_{k-1}."""
    two_x = 2.0 * x
    t = [1.0, x]
    for _ in range(NODES - 2):
        t.append(two_x * t[-1] - t[-2])
    return np.array(t)


def _chebyshev_6(x: float) -> np.ndarray:
    """T_0(x) .. T_5(x): :func:`_chebyshev_any` unrolled (the same operations), for NODES = 6."""
    two_x = 2.0 * x
    t2 = two_x * x - 1.0
    t3 = two_x * t2 - x
    t4 = two_x * t3 - t2
    return np.array((1.0, x, t2, t3, t4, two_x * t4 - t3))


_chebyshev = _chebyshev_6 if NODES == 6 else _chebyshev_any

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
        """Mode objects for the roots at positions ``picks`` (a state carries a handful)."""
        whirls, branches = self.whirls, self.branches
        return modes_from_roots(
            self.indices[picks].tolist(),
            self.roots[picks].tolist(),
            [whirls[k] for k in picks],
            [branches[k] for k in picks],
        )


class Window:
    """A certified window [low, high) of speed (rad/s): every root as a Chebyshev series in speed."""

    __slots__ = ("bearings", "bound", "coefficients", "half", "high", "labels", "low", "mid", "selections")

    def __init__(  # noqa: PLR0917
        self,
        low: float,
        high: float,
        coefficients: np.ndarray,
        labels: Roots,
        bound: np.ndarray,
        bearings: BearingFit | None = None,
    ) -> None:
        self.low = low
        self.high = high
        self.mid = 0.5 * (low + high)
        self.half = 0.5 * (high - low)
        self.coefficients = coefficients  # (NODES, m): root r at x is sum_k T_k(x) coefficients[k, r]
        self.labels = labels  # indices, whirls, branches (and the roots at the low end)
        self.bound = bound  # (m,) certified absolute error of each interpolated root
        self.bearings = bearings  # the bearing coefficients over the window, if certified too
        self.selections: dict[object, object] = {}  # what a caller decided once for the window, by rule

    def basis(self, speed: float) -> np.ndarray:
        """T_0 .. T_{NODES-1} at this speed's place in the window."""
        return _chebyshev((speed - self.mid) / self.half)

    def values(self, speed: float, basis: np.ndarray | None = None) -> np.ndarray:
        """Every root (Im > 0) at this speed, in the order of the labels (``basis``: :meth:`basis` there)."""
        return (self.basis(speed) if basis is None else basis) @ self.coefficients

    def roots(self, speed: float, basis: np.ndarray | None = None) -> Roots | None:
        """The labelled roots at this speed; None where a root's damping sign is not certain."""
        values = self.values(speed, basis)
        if (np.abs(values.real) <= self.bound).any():
            return None
        labels = self.labels
        return Roots(labels.indices, values, labels.whirls, labels.branches, labels.forward)


#: Bearing coefficients as one row per speed: eccentricity ratio, attitude angle, K (4), C (4).
_PER_BEARING = 10
_BEARING = builder(BearingCoefficients)  # built as this, then given its class (value_of, inlined)
#: Certified when, at the window's ends and centre, every interpolated coefficient is within this
#: fraction of its matrix's (or its own) largest value over the window.
BEARING_RTOL = 1e-12


def _bearing_row(bearings: Sequence[BearingCoefficients]) -> np.ndarray:
    row = np.empty(_PER_BEARING * len(bearings))
    for i, b in enumerate(bearings):
        k = _PER_BEARING * i
        row[k] = b.eccentricity_ratio
        row[k + 1] = b.attitude_angle_rad
        row[k + 2 : k + 6] = b.stiffness_n_m.ravel()
        row[k + 6 : k + 10] = b.damping_n_s_m.ravel()
    return row


class BearingFit:
    """The bearings' coefficients over a window: columns that vary as Chebyshev series, columns that
    do not (a linear bearing, NaN for models without a film, a symmetric damping term) as they are."""

    __slots__ = ("_constants", "_layout", "_matrices", "coefficients", "constant", "copies", "meta", "varying")

    def __init__(
        self,
        meta: tuple[tuple[int, str, np.ndarray], ...],
        constant: np.ndarray,
        varying: np.ndarray,
        coefficients: np.ndarray,
        copies: tuple[tuple[int, int], ...],
    ) -> None:
        self.meta = meta  # per bearing: node, model, static load (as the exact coefficients carry them)
        self.constant = constant
        self.varying = varying
        self.coefficients = coefficients
        self.copies = copies  # (column, column it equals at every node)
        # where each column of a row is found in the interpolated values followed by the constant row
        # (a varying column, the column a copy equals, or the constant itself): at() takes every
        # K and C matrix from there in one fancy index, and the scalars by position
        source = {int(j): k for k, j in enumerate(varying.tolist())}
        source.update((j, source[k]) for j, k in copies)
        at = [source.get(j, len(source) - len(copies) + j) for j in range(constant.size)]
        self._constants = None if len(at) == len(source) else constant  # None: every column interpolated
        self._matrices = np.array(
            [at[_PER_BEARING * i + 2 + 4 * m : _PER_BEARING * i + 6 + 4 * m] for i in range(len(meta)) for m in (0, 1)],
            dtype=np.intp,
        ).reshape(2 * len(meta), 2, 2)
        self._layout = tuple(
            (node, model, load, at[_PER_BEARING * i], at[_PER_BEARING * i + 1])
            for i, (node, model, load) in enumerate(meta)
        )

    @classmethod
    def fit(
        cls, template: Sequence[BearingCoefficients], rows: np.ndarray, checked: list[np.ndarray]
    ) -> BearingFit | None:
        """From the rows at the NODES nodes, certified against the rows at the ends and centre (None if not)."""
        first = rows[0]
        same = (rows == first) | (np.isnan(rows) & np.isnan(first))
        constant_cols = same.all(axis=0)
        copies: list[tuple[int, int]] = []
        seen: dict[bytes, int] = {}
        for j in range(rows.shape[1]):
            if constant_cols[j]:
                continue
            key = rows[:, j].tobytes()
            if key in seen:
                copies.append((j, seen[key]))
            else:
                seen[key] = j
        copied = {j for j, _ in copies}
        varying = np.array([j for j in range(rows.shape[1]) if not constant_cols[j] and j not in copied], dtype=np.intp)
        sub = rows[:, varying]
        if not np.isfinite(sub).all():
            return None
        coefficients = _FROM_VALUES @ sub
        scale = np.abs(rows).max(axis=0)
        for i in range(len(template)):  # K and C entries: relative to their matrix's largest
            k = _PER_BEARING * i
            scale[k + 2 : k + 6] = scale[k + 2 : k + 6].max()
            scale[k + 6 : k + 10] = scale[k + 6 : k + 10].max()
        for t, row in zip(_CHECK_T, checked):
            error = np.abs(t @ coefficients - row[varying])
            if not (error <= BEARING_RTOL * scale[varying]).all():
                return None
            unchanged = (row == first) | (np.isnan(row) & np.isnan(first))
            if not unchanged[constant_cols].all() or any(row[j] != row[k] for j, k in copies):
                return None
        meta = tuple((b.node, b.model, b.static_load_n) for b in template)
        constant = first.copy()
        coefficients.setflags(write=False)
        return cls(meta, constant, varying, coefficients, tuple(copies))

    def at(self, speed: float, basis: np.ndarray) -> tuple[BearingCoefficients, ...]:
        """The bearings' coefficients at this speed (``basis``: the window's T_k there)."""
        values = basis.dot(self.coefficients)  # (as basis @ coefficients: the same BLAS call)
        if self._constants is not None:
            values = np.concatenate((values, self._constants))
        matrices = values[self._matrices]  # per bearing: K, C
        matrices.setflags(write=False)
        scalars = values.tolist()
        out = []
        k = 0
        for node, model, load, eccentricity, attitude in self._layout:
            bearing = _BEARING()  # value_of, inlined (per sample)
            bearing.node = node
            bearing.model = model
            bearing.speed_rad_s = speed
            bearing.static_load_n = load
            bearing.eccentricity_ratio = scalars[eccentricity]
            bearing.attitude_angle_rad = scalars[attitude]
            bearing.stiffness_n_m = matrices[k]
            bearing.damping_n_s_m = matrices[k + 1]
            bearing.__class__ = BearingCoefficients
            out.append(bearing)
            k += 2
        return tuple(out)


class Spectrum:
    """The certified windows of one rotor model, built on demand and cached (see the module doc)."""

    def __init__(self, model: RotorModel, campbell: CampbellResult, min_speed_rad_s: float) -> None:
        self.model = model
        self.campbell = campbell
        self.min_speed_rad_s = float(min_speed_rad_s)
        self._windows: OrderedDict[tuple[int, int], Window | None] = OrderedDict()
        self._solutions: OrderedDict[float, ModalSolution | None] = OrderedDict()
        # where the nearest Campbell grid speed, hence branch_ids' reference, changes (its own grid)
        grid = np.asarray(campbell_mod._valid_speeds(campbell), dtype=float)
        self._switches = 0.5 * (grid[1:] + grid[:-1])
        # where a bearing's coefficients are not analytic (a table's speeds): no window across one
        breaks = {float(v) for b in model.bearings for v in getattr(b, "breakpoints_rad_s", ())}
        self._breaks = np.array(sorted(breaks))
        self.counts = {"windows": 0, "failed": 0, "solves": 0, "labelled": 0}
        self._pending: Iterator[None] | None = None  # a build in progress (prepare / work)
        self._pending_keys: set[tuple[int, int]] = set()
        self.last_window: Window | None = None  # the window of the last :meth:`at`
        self._last_level = 0  # the level its lookup started from
        self._one_level = False  # whether every speed of that window starts from that level
        #: the window of the lookup before (with its level and one-level flag): the last one's neighbour
        self._previous: tuple[Window | None, int, bool] = (None, 0, False)

    def __getstate__(self) -> dict:
        """Pickle / deepcopy without a build in progress (a generator; the copy starts it again)."""
        state = self.__dict__.copy()
        state["_pending"] = None
        state["_pending_keys"] = set()
        return state

    # ------------------------------------------------------------------ per sample

    def at(
        self, speed: float, min_width_rad_s: float = 0.0
    ) -> tuple[Roots, tuple[BearingCoefficients, ...] | None] | None:
        """The labelled roots at this speed from its certified window, with the bearings if the window
        certified them too; None where no window at least ``min_width_rad_s`` wide is certified, or
        where a damping sign is not certain (the caller then solves exactly)."""
        window = self.lookup(speed, min_width_rad_s)
        if window is None:
            return None
        basis = window.basis(speed)
        roots = window.roots(speed, basis)
        if roots is None:
            return None
        return roots, (window.bearings.at(speed, basis) if window.bearings is not None else None)

    def lookup(self, speed: float, min_width_rad_s: float = 0.0) -> Window | None:
        """The certified window :meth:`at` takes this speed from (built if need be), or None."""
        window = self.last_window
        if (
            window is not None
            and window.low <= speed < window.high
            and window.high - window.low >= min_width_rad_s
            and (self._one_level or _start_level(speed) == self._last_level)
        ):
            # (the same start level and a window holding both speeds: the same windows above it failed)
            return window
        previous, level, one_level = self._previous  # the window before it (a speed hovering at their edge)
        if (
            previous is not None
            and previous.low <= speed < previous.high
            and previous.high - previous.low >= min_width_rad_s
            and (one_level or _start_level(speed) == level)
        ):
            self._previous = (window, self._last_level, self._one_level)
            self.last_window, self._last_level, self._one_level = previous, level, one_level
            return previous
        self._previous = (window, self._last_level, self._one_level)
        level = _start_level(speed)
        window = self.window(speed, min_width_rad_s)
        self.last_window, self._last_level = window, level
        # every speed of the window starts at this level (the start level rises with the speed)
        self._one_level = window is not None and (
            _start_level(window.low) == level == _start_level(math.nextafter(window.high, 0.0))
        )
        return window

    def roots_at(self, speed: float) -> Roots | None:
        """The labelled roots at this speed (see :meth:`at`)."""
        found = self.at(speed)
        return None if found is None else found[0]

    def window(self, speed: float, min_width_rad_s: float = 0.0) -> Window | None:
        """The certified window holding this speed at the widest level that certifies (and is at least
        ``min_width_rad_s`` wide), built if need be."""
        known, window = self._cached(speed, min_width_rad_s)
        if known:
            return window
        if self._pending is not None and not self._pending_keys.isdisjoint(_keys(speed, min_width_rad_s)):
            self.finish()  # the build in progress is this one's: complete it rather than start again
        return _drive(self._window_steps(speed, min_width_rad_s))

    # ------------------------------------------------------------------ building ahead

    def neighbours(self, rising: bool) -> tuple[float, ...]:
        """Speeds just outside the last window, the one the speed heads for first: what to prepare."""
        window = self.last_window
        if window is None:
            return ()
        above, below = window.high, math.nextafter(window.low, 0.0)
        return (above, below) if rising else (below, above)

    def ready(self, speed: float, min_width_rad_s: float = 0.0) -> bool:
        """Whether :meth:`window` at this speed would build nothing."""
        return self._cached(speed, min_width_rad_s)[0]

    def _cached(self, speed: float, min_width_rad_s: float) -> tuple[bool, Window | None]:
        """(True, what :meth:`window` gives) when the cache decides it without a build, else (False, None):
        the widest certified window holding the speed, or None when every level was tried and failed."""
        windows = self._windows
        for key in _keys(speed, min_width_rad_s):
            if key not in windows:
                return False, None
            if windows[key] is not None:
                return True, windows[key]
        return True, None

    def prepare(self, speed: float, min_width_rad_s: float = 0.0) -> bool:
        """Start building the window of this speed in steps (:meth:`work`), unless it is there or a build
        is already in progress; True if one was started. The window is the same whenever it is built."""
        if self._pending is not None or self.ready(speed, min_width_rad_s):
            return False
        self._pending = self._window_steps(speed, min_width_rad_s)
        self._pending_keys = set(_keys(speed, min_width_rad_s))
        return True

    def work(self) -> bool:
        """One step (about one eigen-solve) of the build in progress; False when there is none."""
        pending = self._pending
        if pending is None:
            return False
        try:
            next(pending)
        except StopIteration:
            self._pending = None
        except Exception:  # the sample that needs this window meets the error itself, in its own solve
            self._pending = None
        return True

    def finish(self) -> None:
        """Complete the build in progress, if any."""
        while self.work():
            pass

    # ------------------------------------------------------------------ building

    def _window_steps(self, speed: float, min_width_rad_s: float = 0.0) -> Iterator[None]:
        """Build (yielding before each solve) and cache the windows :meth:`window` needs; its result."""
        windows = self._windows
        for key in _keys(speed, min_width_rad_s):
            if key in windows:
                window = windows[key]
            else:
                width = math.ldexp(1.0, key[0])
                low = key[1] * width
                window = yield from self._build(low, low + width)
                windows[key] = window
                if len(windows) > MAX_WINDOWS:
                    windows.popitem(last=False)
            if window is not None:
                return window
        return None

    def _labelled(self, speed: float) -> Iterator[None]:
        """The full solve at this speed with Campbell branch ids (cached); None where it does not apply."""
        solutions = self._solutions
        if speed in solutions:
            return solutions[speed]
        yield
        try:
            solution: ModalSolution | None = campbell_mod.assign_branches(self.campbell, self.model.solve(speed))
        except ModelNotApplicable:
            solution = None
        self.counts["labelled"] += 1
        solutions[speed] = solution
        if len(solutions) > MAX_SOLUTIONS:
            solutions.popitem(last=False)
        return solution

    def _eigenvalues(self, speed: float) -> tuple[np.ndarray, tuple[BearingCoefficients, ...]]:
        """Eigenvalues (unordered) and the bearings at this speed (ModelNotApplicable)."""
        self.counts["solves"] += 1
        bearings = self.model.bearing_coefficients(speed)
        return eigvals(self.model.state_matrix(speed, bearings)), bearings

    def _build(self, low: float, high: float) -> Iterator[None]:
        """The window [low, high) if it can be certified, else None (yielding before each solve)."""
        if low < self.min_speed_rad_s or low <= 0.0 or not math.isfinite(high):
            return None
        inside = np.count_nonzero((self._switches > low) & (self._switches < high))
        kinked = np.count_nonzero((self._breaks > low) & (self._breaks < high))
        window = None
        if inside <= 1 and not kinked:  # labels equal at both ends then hold in between
            try:
                window = yield from self._certify(low, high)
            except ModelNotApplicable:
                window = None
        self.counts["windows" if window is not None else "failed"] += 1
        return window

    def _certify(self, low: float, high: float) -> Iterator[None]:
        mid, half = 0.5 * (low + high), 0.5 * (high - low)
        ends = [(yield from self._labelled(low)), (yield from self._labelled(high))]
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
        bearing_rows = []
        for speed in speeds:
            yield
            eigenvalues, bearings = self._eigenvalues(speed)
            bearing_rows.append(_bearing_row(bearings))
            roots = _positive(eigenvalues, m, real_count)
            matched = track.follow(speed, roots) if roots is not None else None
            if matched is None:
                return None
            values.append(matched)
        centre = values.pop(NODES // 2)
        centre_bearings = bearing_rows.pop(NODES // 2)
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
        coefficients = _FROM_VALUES @ np.array(values)  # (NODES, m)
        if _closest_between(coefficients) <= SEPARATION_RTOL:  # the nodes and ends included
            return None
        misfit = np.zeros(m)
        for t, exact in zip(_CHECK_T, checks):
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
        checked = [_bearing_row(ends[0].bearings), centre_bearings, _bearing_row(ends[1].bearings)]
        bearings = BearingFit.fit(ends[0].bearings, np.array(bearing_rows), checked)
        return Window(low, high, coefficients, first, bound, bearings)


def _start_level(speed: float) -> int:
    """The widest level tried at this speed: the largest power of 2 rad/s below WINDOW_REL of it."""
    return min(max(math.frexp(WINDOW_REL * speed)[1] - 1, MIN_LEVEL), MAX_LEVEL)


def _keys(speed: float, min_width_rad_s: float = 0.0) -> Iterator[tuple[int, int]]:
    """The windows holding this speed, widest (about WINDOW_REL of it) first, down to MIN_LEVEL or the
    narrowest at least ``min_width_rad_s`` wide: (level, index)."""
    level = _start_level(speed)
    while level >= MIN_LEVEL:
        width = math.ldexp(1.0, level)
        if width < min_width_rad_s:
            return
        yield level, math.floor(speed / width)
        level -= 1


def _drive(steps: Iterator[None]) -> Window | None:
    """Run a build to its end; its result."""
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value


def _positive(eigenvalues: np.ndarray, m: int, real_count: int) -> np.ndarray | None:
    """The roots with Im > 0, if there are ``m`` of them and ``real_count`` real ones (else None)."""
    pos = eigenvalues[eigenvalues.imag > 0]
    if pos.size != m or eigenvalues.size - 2 * m != real_count:
        return None
    return pos


class _Track:
    """Roots followed along increasing speed, each matched to its predicted place (see :func:`_match`)."""

    def __init__(self, speed: float, roots: np.ndarray) -> None:
        self.points: list[tuple[float, np.ndarray]] = [(speed, roots)]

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
        """Position in ``values`` of each followed root (and follow them there), or None if none matches."""
        order = _match(values, self._predicted(speed))
        if order is None:
            return None
        self.points.append((speed, values[order]))
        return order

    def follow(self, speed: float, values: np.ndarray) -> np.ndarray | None:
        """The values in the order of the followed roots, or None if none matches."""
        order = self.permutation(speed, values)
        return None if order is None else values[order]


_FINE = np.polynomial.chebyshev.chebvander(np.linspace(-1.0, 1.0, 33), NODES - 1)


def _closest_between(coefficients: np.ndarray) -> float:
    """A lower bound of how close two interpolated roots come anywhere in the window, relative to the
    smaller modulus: on 32 sub-intervals, the smaller end distance less the change across it."""
    roots = _FINE @ coefficients  # (33, m)
    m = roots.shape[1]
    if m < 2:
        return math.inf
    i, j = np.triu_indices(m, 1)
    diff = roots[:, i] - roots[:, j]
    size = np.abs(roots)
    scale = np.minimum(size[:, i], size[:, j])
    distance = np.abs(diff) / scale
    change = np.abs(np.diff(diff, axis=0)) / np.minimum(scale[1:], scale[:-1])
    return float((np.minimum(distance[1:], distance[:-1]) - change).min())


def _match(values: np.ndarray, target: np.ndarray) -> list[int] | None:
    """For each target root the position of its value: the assignment of least total distance
    (each root its nearest value when those are all different), every match within MATCH_RTOL of
    its modulus; None otherwise. A wrong pairing of two close roots is not ruled out here: the
    window's checks against exact solves at its ends and centre reject it (an interpolant through
    swapped values misses them by about the roots' distance, far above CHECK_RTOL)."""
    m = target.size
    if values.size != m:
        return None
    if m == 0:
        return []
    cost = np.abs(np.subtract.outer(target, values)) / np.abs(target)[:, None]
    best = cost.argmin(axis=1)
    if m > 1 and np.bincount(best, minlength=m).max() > 1:
        best = scipy.optimize.linear_sum_assignment(cost)[1]  # rows come back in order
    matched = cost[np.arange(m), best]
    if not matched.max() <= MATCH_RTOL:
        return None
    return best.tolist()


__all__: Sequence[str] = ("Roots", "Spectrum", "Window", "eigvals")
