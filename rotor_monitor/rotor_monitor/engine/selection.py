"""Which modes a monitoring state carries, and a certificate that decides it once per speed window.

A state carries the modes nearest the watched order lines (by order separation), the least-damped
mode over all modes (by log decrement) and the weakest excitable one (the least-damped forward mode
within the excitation band of an order line). :func:`pick` decides that from all roots
at one speed, as arrays.

Inside a certified speed window (:mod:`rotor_monitor.engine.spectrum`) every root is a polynomial
in speed, so the choice can often be decided for the whole window at once: :func:`certify` bounds
each root's real part, frequency, log decrement and order separation on 32 sub-intervals (the
values at their ends, widened by a bound on the polynomial's change in between and by the window's
error bound) and accepts only if, on every sub-interval, those intervals put the same roots in the
same places with no overlap: the same shown roots in the same order, the same excitable set, at most
MAX_CANDIDATES roots that can be the least damped (and the weakest excitable) anywhere in the window,
and no real part within the window's error bound of zero. Where two roots' log decrements cross
inside the window (a near-degenerate pair), both are carried and each sample takes the lesser.
A sample in such a window then evaluates only the few roots it carries (:meth:`Selection.at`),
with the same result :func:`pick` gives up to rounding (~1e-16 relative). Whether a window is
certified depends on the window and the rule only, never on the samples, so the node and its replay
take the same path at every sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rotor_monitor.engine.spectrum import NODES
from rotor_monitor.engine.state import ModeView
from rotor_monitor.physics.types import Mode, Whirl, builder, value_of

if TYPE_CHECKING:  # pragma: no cover
    from rotor_monitor.engine.spectrum import Roots, Window

#: Sub-intervals of a window on which :func:`certify` bounds every root.
SUB_INTERVALS = 32
#: At most this many roots may be the least damped (or the weakest excitable) in a certified window:
#: each sample then evaluates them all and takes the least, as :func:`pick` does from all roots.
MAX_CANDIDATES = 3
_GRID_X = np.linspace(-1.0, 1.0, SUB_INTERVALS + 1)
_GRID_T = np.polynomial.chebyshev.chebvander(_GRID_X, NODES - 1)  # T_k at the sub-intervals' ends
_CENTRE_T = np.polynomial.chebyshev.chebvander(np.zeros(1), NODES - 1)[0]  # T_k at the centre
_K_SQUARED = np.arange(NODES, dtype=float) ** 2  # bounds |T_k'| on [-1, 1]
_TWO_PI = 2.0 * math.pi
#: a Mode and a ModeView are built as these, then given their class (see :func:`builder`)
_MODE, _VIEW = builder(Mode), builder(ModeView)


@dataclass(frozen=True)
class SelectionRule:
    """What a state carries: ``nearest`` modes nearest the watched ``orders`` (x running speed) and
    the weakest forward mode within ``band_pct`` (%) of one."""

    orders: tuple[float, ...]
    nearest: int
    band_pct: float


class Picked:
    """The modes one state carries: views nearest the order lines (nearest first), the least-damped
    mode over all modes, the weakest excitable mode (None if no mode is excitable).

    A state keeps only the least-damped mode's log decrement (``least_log_decrement``); a window's
    choice (:meth:`Selection.at`) makes its Mode object only when asked for (an alert's), from the
    same root and labels, so the same object either way.
    """

    __slots__ = ("_least", "_least_of", "least_log_decrement", "nearest", "weakest")

    def __init__(self, nearest: tuple[ModeView, ...], least: Mode, weakest: Mode | None) -> None:
        self.nearest = nearest
        self.weakest = weakest
        self._least: Mode | None = least
        self._least_of: tuple[int, complex, Whirl, int] | None = None
        self.least_log_decrement: float = least.log_decrement

    @property
    def least(self) -> Mode:
        """The least-damped mode over all modes."""
        least = self._least
        if least is None:
            least = self._least = _mode(*self._least_of)  # type: ignore[misc]
        return least


def _mode(index: int, lam: complex, whirl: Whirl, branch: int) -> Mode:
    """The Mode of a root with these labels (the operations of :meth:`Selection.at`)."""
    re, im = lam.real, lam.imag
    mode = _MODE()  # value_of, inlined
    mode.index = index
    mode.eigenvalue = lam
    mode.frequency_rad_s = im
    mode.damping_ratio = -re / abs(lam)
    mode.log_decrement = -_TWO_PI * re / im
    mode.whirl = whirl
    mode.branch = branch
    mode.__class__ = Mode
    return mode  # type: ignore[return-value]


_ARANGES: dict[int, np.ndarray] = {}


def _arange(m: int) -> np.ndarray:
    """np.arange(m), cached (read-only): the hot path asks for the same few sizes at every sample."""
    out = _ARANGES.get(m)
    if out is None:
        out = np.arange(m)
        out.setflags(write=False)
        if len(_ARANGES) < 64:
            _ARANGES[m] = out
    return out


def pick(roots: Roots, speed: float, rule: SelectionRule, orders: np.ndarray) -> Picked | None:
    """The modes a state carries at this speed (rad/s), from all its roots; None if there are none.

    Vectorised over the modes; orderings: views by (order separation, frequency, real part), least
    damped by (log dec, frequency, real part), weakest excitable by (log dec, frequency, separation,
    real part). ``orders``: ``rule.orders`` as an array.
    """
    lam = roots.roots
    if lam.size == 0:
        return None
    re, freq = lam.real, lam.imag
    logdec = -_TWO_PI * re / freq
    nearest_order: np.ndarray | None = None
    if orders.size == 1 and speed > 1e-200:  # the common case: one watched order (1x)
        line = orders[0] * speed
        sep = np.abs(freq - line) / line * 100.0
        single = float(orders[0])
    elif orders.size:
        lines = orders * speed
        with np.errstate(over="ignore"):  # a speed of 1e-300 rad/s: inf, as float division gives
            sep_all = np.abs(freq[None, :] - lines[:, None]) / lines[:, None] * 100.0
        at = sep_all.argmin(axis=0)
        sep = sep_all[at, _arange(lam.size)]
        nearest_order = orders[at]
    else:
        sep = np.full(lam.size, math.inf)
        single = math.nan
    by_view = np.lexsort((re, freq, sep))
    least_k = int(np.lexsort((re, freq, logdec))[0])
    shown = by_view[: rule.nearest].tolist()
    excitable = (roots.forward & (sep <= rule.band_pct)).nonzero()[0]
    weakest_k = -1
    if excitable.size == 1:
        weakest_k = int(excitable[0])
    elif excitable.size:
        keys = (re[excitable], sep[excitable], freq[excitable], logdec[excitable])
        weakest_k = int(excitable[np.lexsort(keys)[0]])
    wanted = [*shown, least_k] if weakest_k < 0 else [*shown, least_k, weakest_k]
    picks = list(dict.fromkeys(wanted))  # one Mode object per root
    mode_of = dict(zip(picks, roots.modes(picks)))
    seps = sep.tolist()
    nearest = tuple(
        value_of(
            ModeView,
            mode=mode_of[k],
            nearest_order=single if nearest_order is None else float(nearest_order[k]),
            order_separation_pct=seps[k],
        )
        for k in shown
    )
    return Picked(nearest, mode_of[least_k], mode_of.get(weakest_k))


class Selection:
    """A certified choice over one window: which roots a state carries there, and their series.

    ``at`` evaluates only those roots (one small product) and builds the Picked that :func:`pick` would
    give, with scalar arithmetic for the handful of modes.
    """

    __slots__ = (
        "_eager",
        "_lazy_least",
        "_rows",
        "branches",
        "indices",
        "labels",
        "least",
        "order",
        "picks",
        "series",
        "shown",
        "weakest",
        "whirls",
    )

    def __init__(self, window: Window, order: float, shown: list[int], least: list[int], weakest: list[int]) -> None:
        picks = list(dict.fromkeys([*shown, *least, *weakest]))
        labels = window.labels
        self.order = order
        self.shown = tuple(picks.index(k) for k in shown)  # positions in picks: 0, 1, ... (picks start with them)
        # the candidates for the least damped and the weakest excitable root (one, mostly)
        self.least = tuple(picks.index(k) for k in least)
        self.weakest = tuple(picks.index(k) for k in weakest)
        self.picks = tuple(picks)
        self.series = window.coefficients[:, picks]  # (NODES, len(picks)), read-only
        self.series.setflags(write=False)
        self.indices = labels.indices[picks].tolist()
        self.whirls = [labels.whirls[k] for k in picks]
        self.branches = [labels.branches[k] for k in picks]
        self.labels = tuple(zip(self.indices, self.whirls, [int(b) for b in self.branches]))
        #: per pick, its labels and whether a state shows it (nearest the order line): what at() loops over
        self._rows = tuple((*label, k < len(shown)) for k, label in enumerate(self.labels))
        #: the one candidate for the least damped when it is the last pick and nothing else needs its Mode:
        #: at() then makes only its log decrement (and the Mode when asked for, see Picked)
        lone = len(self.least) == 1 and self.least[0] == len(picks) - 1 and self.least[0] not in self.shown
        self._lazy_least = lone and self.least[0] not in self.weakest
        self._eager = self._rows[:-1] if self._lazy_least else self._rows  # the picks whose Mode at() makes

    def at(self, speed: float, basis: np.ndarray) -> Picked:
        """The Picked at this speed (rad/s) in the window (``basis``: the window's T_k there)."""
        roots = basis.dot(self.series).tolist()  # (as basis @ series: the same BLAS call, sooner)
        new = object.__new__  # value_of and modes_from_roots, inlined (per sample)
        order = self.order
        line = order * speed
        modes = []
        nearest = []
        picked = new(Picked)
        picked._least = None
        if self._lazy_least:  # the last pick: its log decrement now, its Mode on demand
            index, whirl, branch, _ = self._rows[-1]
            lam = roots[-1]
            picked._least_of = (index, lam, whirl, branch)
            picked.least_log_decrement = -_TWO_PI * lam.real / lam.imag
        for (index, whirl, branch, shown), lam in zip(self._eager, roots):
            re, im = lam.real, lam.imag
            mode = _MODE()
            mode.index = index
            mode.eigenvalue = lam
            mode.frequency_rad_s = im
            mode.damping_ratio = -re / abs(lam)
            mode.log_decrement = -_TWO_PI * re / im
            mode.whirl = whirl
            mode.branch = branch
            mode.__class__ = Mode
            modes.append(mode)
            if shown:  # (the shown roots are the first picks, in their order)
                view = _VIEW()
                view.mode = mode
                view.nearest_order = order
                view.order_separation_pct = abs(im - line) / line * 100.0
                view.__class__ = ModeView
                nearest.append(view)
        picked.nearest = tuple(nearest)
        least, weakest = self.least, self.weakest
        if not self._lazy_least:
            if len(least) == 1:
                least_mode = modes[least[0]]
            else:  # as pick() orders them: log decrement, frequency, real part
                least_mode = min(
                    (modes[k] for k in least), key=lambda m: (m.log_decrement, m.frequency_rad_s, m.eigenvalue.real)
                )
            picked._least = least_mode
            picked._least_of = None
            picked.least_log_decrement = least_mode.log_decrement
        if len(weakest) <= 1:
            picked.weakest = modes[weakest[0]] if weakest else None
        else:  # log decrement, frequency, separation from the order line, real part
            picked.weakest = min(
                (modes[k] for k in weakest),
                key=lambda m: (m.log_decrement, m.frequency_rad_s, abs(m.frequency_rad_s - line), m.eigenvalue.real),
            )
        return picked  # type: ignore[no-any-return]


def certify(window: Window, rule: SelectionRule) -> Selection | None:
    """The choice :func:`pick` makes, if it is the same at every speed of the window and no damping
    sign there is uncertain; None otherwise (then each sample picks from all its roots).

    Orderings are certified pairwise on each sub-interval, from series in which what two roots share
    cancels: root a is nearer the order line o Omega than root b exactly when
    (f_a - f_b) (f_a + f_b - 2 o Omega) < 0; a forward root is inside the excitation band b exactly
    when f - o (1 + b) Omega <= 0 <= f - o (1 - b) Omega.
    Every one of these is a polynomial in the window's x whose sign is certified on a sub-interval by
    :func:`_signs`. The least-damped root's log decrement (and the weakest excitable one's) must stay
    below every other's by intervals.
    """
    if len(rule.orders) != 1 or not rule.orders[0] > 0.0:
        return None
    coefficients = window.coefficients
    m = coefficients.shape[1]
    if m == 0 or window.low <= 0.0:
        return None
    bound = window.bound
    re, f = coefficients.real, coefficients.imag
    if not (_signs(re, bound) != 0).all() or not (_signs(f, bound) == 1).all():
        return None  # a damping sign some sample would solve exactly for, or a root leaving Im > 0
    order = float(rule.orders[0])
    line = np.zeros((coefficients.shape[0], 1))  # o Omega(x) = o (mid + half x), as a series
    line[0, 0], line[1, 0] = order * window.mid, order * window.half
    centre = _CENTRE_T @ coefficients  # every root at the window's centre
    c_re, c_f = centre.real, centre.imag
    c_sep = np.abs(c_f - line[0, 0]) / line[0, 0] * 100.0
    by_view = np.lexsort((c_re, c_f, c_sep)).tolist()
    n = min(rule.nearest, m)
    shown = by_view[:n]
    firsts = [*shown[:-1], *([shown[-1]] * (m - n))] if n else []
    seconds = [*shown[1:], *by_view[n:]] if n else []
    if firsts:
        a, b = np.array(firsts), np.array(seconds)
        slack = bound[a] + bound[b]
        apart = _signs(f[:, a] - f[:, b], slack) * _signs(f[:, a] + f[:, b] - 2.0 * line, slack)
        if not (apart == -1).all():
            return None
    least = _least_damped(re, f, bound)
    if least is None:
        return None  # more than MAX_CANDIDATES roots may be the least damped somewhere
    forward = window.labels.forward
    band = rule.band_pct / 100.0
    upper = _signs(f - (1.0 + band) * line, bound)
    lower = _signs(f - (1.0 - band) * line, bound)
    inside = forward & (upper == -1) & (lower == 1)
    outside = ~forward | (upper == 1) | (lower == -1)
    if not (inside | outside).all() or not (inside == inside[0]).all():
        return None
    excitable = inside[0].nonzero()[0]
    weakest: list[int] = []
    if excitable.size == 1:
        weakest = [int(excitable[0])]
    elif excitable.size:
        first = _least_damped(re[:, excitable], f[:, excitable], bound[excitable])
        if first is None:
            return None
        weakest = [int(excitable[k]) for k in first]
    return Selection(window, order, shown, least, weakest)


def _intervals(series: np.ndarray, slack: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sub-interval (rows) and real Chebyshev series (columns of ``series``, (NODES, k)): bounds
    (lo, hi) of the series on the whole sub-interval, widened by ``slack`` ((k,)). The values at the
    sub-interval's ends, widened by the most the series can change within 1/SUB_INTERVALS of an end
    in x (|T_k'| <= k^2 on [-1, 1])."""
    ends = _GRID_T @ series
    change = _K_SQUARED @ np.abs(series) / SUB_INTERVALS + slack
    return np.minimum(ends[1:], ends[:-1]) - change, np.maximum(ends[1:], ends[:-1]) + change


def _signs(series: np.ndarray, slack: np.ndarray) -> np.ndarray:
    """+1 or -1 where a series is certainly positive or negative on a whole sub-interval even when
    moved by ``slack``, else 0 (per sub-interval and series: :func:`_intervals`)."""
    lo, hi = _intervals(series, slack)
    return (lo > 0.0).astype(int) - (hi < 0.0)


def _least_damped(re: np.ndarray, f: np.ndarray, bound: np.ndarray) -> list[int] | None:
    """The roots that may have the least log decrement -2 pi Re / f somewhere in the window, by
    intervals (the corners of each root's Re and f intervals on each sub-interval; f > 0 certified):
    on a sub-interval, a root whose lowest value is above some root's highest is never the least
    there. One root when one is below every other on every sub-interval; None if f > 0 is not
    certain or more than MAX_CANDIDATES roots remain (then each sample picks from all roots)."""
    re_lo, re_hi = _intervals(re, bound)
    f_lo, f_hi = _intervals(f, bound)
    if not (f_lo > 0.0).all():
        return None
    corners = [-_TWO_PI * r / q for r in (re_lo, re_hi) for q in (f_lo, f_hi)]
    lo, hi = np.minimum.reduce(corners), np.maximum.reduce(corners)
    ceiling = hi.min(axis=1, keepdims=True)  # per sub-interval: the least damped is at most this
    candidates = (lo <= ceiling).any(axis=0).nonzero()[0]
    if candidates.size > MAX_CANDIDATES:
        return None
    return candidates.tolist()
