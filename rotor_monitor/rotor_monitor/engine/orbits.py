"""Predicted 1x orbits at the bearings and seals, and the seal rub risk (issue 17, part 3, live).

For each governing case, a state carries the major semi-axis (m) of the steady unbalance orbit at
every bearing and seal node at the running speed, and its fraction of the element's running radial
clearance. SEAL_RUB_RISK (WARN, under the critical-speed proximity concern) asks for attention when
a seal's orbit exceeds ``monitor.max_seal_clearance_fraction`` of its running clearance in any
governing case: a rub is what a pump running near a poorly separated wet critical risks first.

Unbalance: ISO 21940-11's grade ``monitor.balance_grade_mm_s`` (e = G / Omega_max, Omega_max the top
of the analysed speed range, u = rotor mass x e), placed as API 684 places it to excite each mode in
turn: one set per watched forward critical of the case in range, at that mode's antinode, phase 0
(the middle node when there is none). An element's amplitude is the largest over the sets.

Speed: the response is solved exactly (:func:`rotor_monitor.physics.response.displacements`, the
bearings and seals at that speed) on a grid of speeds Omega_k = (1 + step) ** k rad/s, each on
first use and kept, and a sample takes the cubic (four-point Lagrange) interpolation of the complex
amplitudes between the grid speeds around it. That is a function of the speed alone, so states stay
deterministic and a replay reproduces them bit for bit. Its error is about 10 (AF x step) ** 4 of the
amplitude for a resonance of amplification factor AF, so the step follows the case's sharpest 1x
critical (:func:`grid_step`: 0.15 / AF, from 0.1 % to 2 %), which bounds it near 0.5 %
(test/test_orbits.py checks it against the exact solve through the default rotor's sharp criticals
and the wet pump's broad ones).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from rotor_monitor.config import MonitorConfig
from rotor_monitor.engine.alerts import AlertBook, Wants
from rotor_monitor.engine.state import Concern, ElementOrbit, Level
from rotor_monitor.errors import ModelNotApplicable
from rotor_monitor.physics.response import Unbalance, antinode, force_vector, grade_unbalance
from rotor_monitor.physics.rotor import DOF_PER_NODE, RotorModel
from rotor_monitor.physics.types import CriticalSpeed, builder

if TYPE_CHECKING:  # cases builds the Orbits of a case
    from rotor_monitor.engine.cases import CaseRun

#: Relative spacing of the exactly solved grid speeds: GRID_SHARPNESS / AF of the case's sharpest 1x
#: critical, within GRID_STEP_MIN .. GRID_STEP_MAX (the interpolation's error is about 10 (AF x step)^4).
GRID_SHARPNESS = 0.15
GRID_STEP_MIN = 1e-3
GRID_STEP_MAX = 2e-2
#: Below this speed (rad/s) the grid's speeds crowd together: solved exactly at every sample.
MIN_GRID_SPEED_RAD_S = 1.0
#: A rub-risk alert, once up, clears when the orbit falls this far (fraction of the clearance) below the limit.
RUB_HYSTERESIS = 0.02
_ORBIT = builder(ElementOrbit)  # an ElementOrbit is built as this, then given its class

#: Grid speeds kept per case (beyond it the cache starts afresh: correct, slower).
GRID_CACHE_LIMIT = 100_000
#: Interpolation intervals kept per case, the most recent ones (each a function of its grid speeds).
INTERVALS_KEPT = 8


def grid_step(criticals: Sequence[CriticalSpeed]) -> float:
    """The grid's relative step for a case with these critical speeds: fine enough for the sharpest
    resonance the unbalance drives (the 1x criticals; every critical when none is of order 1)."""
    ones = [c for c in criticals if abs(c.order - 1.0) <= 1e-9] or list(criticals)
    sharpest = max((c.amplification_factor for c in ones if math.isfinite(c.amplification_factor)), default=math.inf)
    return min(GRID_STEP_MAX, max(GRID_STEP_MIN, GRID_SHARPNESS / sharpest))


def running_clearance_m(element: object) -> float:
    """An element's radial clearance (m) as the model has it (a case's factor applied), NaN if none."""
    parameters = getattr(element, "parameters", None)  # an annular seal
    config = getattr(element, "config", None)  # a film bearing
    for source in (parameters, config):
        value = getattr(source, "radial_clearance_m", None)
        if value is not None:
            return float(value)
    return math.nan


def placements(
    model: RotorModel, criticals: Sequence[CriticalSpeed], grade_mm_s: float, top_speed_rad_s: float
) -> tuple[tuple[Unbalance, ...], ...]:
    """API 684's unbalance sets: the grade unbalance at the antinode of each forward critical in turn
    (the middle node without one); nodes repeated once."""
    nodes: list[int] = []
    for critical in sorted(criticals, key=lambda c: c.speed_rad_s):
        if critical.whirl.value == "forward":
            node = antinode(model, critical.speed_rad_s, critical.frequency_rad_s)
            if node not in nodes:
                nodes.append(node)
    if not nodes:
        nodes.append(model.node_count // 2)
    unbalance = grade_unbalance(model, grade_mm_s, top_speed_rad_s, 0) if grade_mm_s > 0.0 else None
    magnitude = 0.0 if unbalance is None else unbalance.magnitude_kg_m
    return tuple((Unbalance(node, magnitude, 0.0),) for node in nodes)


class Orbits:
    """The predicted orbits of one case: the grid of solved speeds and the interpolation between them."""

    def __init__(self, model: RotorModel, sets: tuple[tuple[Unbalance, ...], ...], step: float = GRID_STEP_MIN) -> None:
        self.model = model
        self.sets = sets
        self.step = step  # the grid speeds' relative spacing
        self._ratio = 1.0 + step
        self._log_step = math.log1p(step)
        elements = [("bearing", i, int(b.node), running_clearance_m(b)) for i, b in enumerate(model.bearings)]
        elements += [("seal", i, int(s.node), running_clearance_m(s)) for i, s in enumerate(model.seals)]
        self.elements = tuple(elements)
        self.seals = len(model.seals)  # how many of the elements are seals (after the bearings)
        nodes = sorted({node for _, _, node, _ in elements})
        row = {node: j for j, node in enumerate(nodes)}
        self._rows = tuple(row[node] for _, _, node, _ in elements)
        self._n = len(nodes)
        self._dofs = np.array([DOF_PER_NODE * n for n in nodes] + [DOF_PER_NODE * n + 1 for n in nodes], dtype=int)
        self._grid: dict[int, np.ndarray] = {}
        self._min_speed = model.min_speed_rad_s()
        self._stiffness = model.K_shaft.astype(complex)  # K of shaft and discs ...
        self._inertia = model.M - 1j * model.G  # ... and M - i G: the dynamic stiffness K - Omega^2 (M - i G)
        #: the unbalance forces per (rad/s)^2, one column per set: F_x = u e^{i phi}, F_y = -i F_x
        self._unit_forces = np.stack([force_vector(model, 1.0, u) for u in sets], axis=1)
        self._k: int | None = None  # the interval of the last sample, and its stack (_interval)
        #: (amplitudes, speeds, inverse denominators) of the interval ``_k``
        self._last: tuple[tuple[list[complex], ...], tuple[float, ...], tuple[float, ...]] | None = None
        #: with one unbalance set, per element of the interval ``_k``: its x and its y amplitude at the
        #: four grid speeds (what :meth:`at` interpolates for it), with the element's fields
        self._points: tuple[tuple[str, int, int, float, tuple[complex, ...], tuple[complex, ...]], ...] = ()
        self._intervals: dict[int, tuple[tuple, tuple]] = {}  # recent intervals by k: (_last, _points)

    def solved(self, k: int) -> np.ndarray:
        """Complex amplitudes at the element nodes' x then y DoFs (rows), per set (columns), at grid
        speed k (solved on first use). Raises ModelNotApplicable below the model's lowest speed."""
        q = self._grid.get(k)
        if q is None:
            q = self.exact(self.grid_speed(k))
            if len(self._grid) >= GRID_CACHE_LIMIT:
                self._grid.clear()
            self._grid[k] = q
        return q

    def exact(self, speed: float) -> np.ndarray:
        """The amplitudes at the element nodes solved at this very speed (what the grid holds):
        (K - Omega^2 (M - i G) + i Omega C) Q = Omega^2 F1, the shaft's part assembled once (``_shaft``),
        the bearings' and seals' 2x2 blocks added at their nodes (the equation of
        :func:`rotor_monitor.physics.response.displacements`, which test/test_orbits.py checks it against)."""
        model = self.model
        w2 = speed * speed
        z = self._stiffness - w2 * self._inertia
        for c in model.bearing_coefficients(speed):
            xy = slice(DOF_PER_NODE * c.node, DOF_PER_NODE * c.node + 2)
            z[xy, xy] += c.stiffness_n_m + (1j * speed) * c.damping_n_s_m
        for seal, c in zip(model.seals, model.seal_coefficients(speed)):
            xy = slice(DOF_PER_NODE * seal.node, DOF_PER_NODE * seal.node + 2)
            block = c.stiffness_n_m + (1j * speed) * c.damping_n_s_m
            z[xy, xy] += block - w2 * c.mass_kg if seal.mass_varies else block  # (a constant one is in M)
        return np.linalg.solve(z, self._unit_forces)[self._dofs] * w2

    def has(self, k: int) -> bool:
        return k in self._grid

    def grid_speed(self, k: int) -> float:
        """The k-th grid speed (rad/s): (1 + step) ** k."""
        return self._ratio**k

    def index(self, speed: float) -> int:
        """The grid interval holding this speed (> 0): grid_speed(k) <= speed < grid_speed(k + 1)."""
        k = math.floor(math.log(speed) / self._log_step)
        while self.grid_speed(k) > speed:
            k -= 1
        while self.grid_speed(k + 1) <= speed:
            k += 1
        return k

    def _interval(self, k: int) -> tuple[tuple[list[complex], ...], tuple[float, ...], tuple[float, ...]]:
        """The amplitudes at grid speeds k - 1 .. k + 2 (four flat lists, rows x sets), those speeds,
        and the inverse denominators of their Lagrange weights (the last INTERVALS_KEPT intervals
        kept: a speed hovering at a grid speed goes back and forth between two)."""
        if k != self._k:
            known = self._intervals.pop(k, None)
            if known is None:
                known = self._make_interval(k)
                if len(self._intervals) >= INTERVALS_KEPT:
                    self._intervals.pop(next(iter(self._intervals)))
            self._intervals[k] = known  # (the most recent last)
            self._k, (self._last, self._points) = k, known
        return self._last  # type: ignore[return-value]

    def _make_interval(self, k: int) -> tuple[tuple, tuple]:
        """The interval k's (amplitudes, speeds, inverse denominators) and, with one unbalance set,
        its per-element points (see ``_points``)."""
        s = tuple(self.grid_speed(j) for j in (k - 1, k, k + 1, k + 2))
        inv = []
        for i in range(4):
            den = 1.0
            for j in range(4):
                if j != i:
                    den *= s[i] - s[j]
            inv.append(1.0 / den)
        stack = tuple(self.solved(j).ravel().tolist() for j in (k - 1, k, k + 1, k + 2))
        points: tuple = ()
        if len(self.sets) == 1:
            by_position = tuple(zip(*stack))
            points = tuple(
                (*element, by_position[row], by_position[row + self._n])
                for element, row in zip(self.elements, self._rows)
            )
        return (stack, s, tuple(inv)), points

    def _usual(self, speed: float) -> bool:
        """Make the interval holding this speed the last one, as amplitudes() takes it; False where
        amplitudes() solves exactly instead (below the grid, the lowest grid speed below the model's)."""
        if speed < MIN_GRID_SPEED_RAD_S:
            return False
        k = self.index(speed)
        if self.grid_speed(k - 1) <= self._min_speed * 1.0001:
            return False
        self._interval(k)
        return True

    def amplitudes(self, speed: float) -> list[complex]:
        """Complex amplitudes at this speed (> the model's lowest), flat: the x then y DoFs of the
        element nodes (rows) by sets (columns). The cubic interpolation of the grid speeds k - 1 ..
        k + 2 around it, or the exact solve where the lowest of them lies below the model's range.
        Plain Python complex arithmetic: a few dozen numbers, cheaper than numpy calls on them."""
        last = self._last
        if last is not None and last[1][1] <= speed < last[1][2]:  # the last sample's interval: the usual case
            (q0, q1, q2, q3), (s0, s1, s2, s3), (i0, i1, i2, i3) = last
        else:
            if speed < MIN_GRID_SPEED_RAD_S:
                return self._exact_or_nan(speed)
            k = self.index(speed)
            if self.grid_speed(k - 1) <= self._min_speed * 1.0001:
                return self._exact_or_nan(speed)
            (q0, q1, q2, q3), (s0, s1, s2, s3), (i0, i1, i2, i3) = self._interval(k)
        d0, d1, d2, d3 = speed - s0, speed - s1, speed - s2, speed - s3
        w0, w1, w2, w3 = d1 * d2 * d3 * i0, d0 * d2 * d3 * i1, d0 * d1 * d3 * i2, d0 * d1 * d2 * i3
        return [a * w0 + b * w1 + c * w2 + d * w3 for a, b, c, d in zip(q0, q1, q2, q3)]

    def _exact_or_nan(self, speed: float) -> list[complex]:
        """The exact solve at this speed, flat; NaN where the dynamic stiffness is singular there."""
        try:
            return self.exact(speed).ravel().tolist()  # type: ignore[no-any-return]
        except np.linalg.LinAlgError:
            return [complex(math.nan, math.nan)] * (2 * self._n * len(self.sets))

    def major_semi_axes_m(self, speed: float) -> list[float]:
        """The orbit's major semi-axis (m) at each element node, the largest over the sets."""
        q = self.amplitudes(speed)
        sets = len(self.sets)
        offset = self._n * sets  # where the y rows start
        if sets == 1:  # one unbalance set (one forward critical): a node's x and y are offset apart
            return [(abs(x + 1j * y) + abs(x - 1j * y)) * 0.5 for x, y in zip(q[:offset], q[offset:])]
        out = []
        for j in range(0, offset, sets):
            best = 0.0
            for p in range(j, j + sets):
                x, iy = q[p], 1j * q[p + offset]
                a = (abs(x + iy) + abs(x - iy)) * 0.5  # forward + backward circle radii
                best = max(best, a)
            out.append(best)
        return out

    def at(self, speed: float) -> tuple[ElementOrbit, ...]:
        """Every element's orbit at this speed (rad/s, where the model applies)."""
        last = self._last
        if last is None or not last[1][1] <= speed < last[1][2]:
            if not self._usual(speed):
                return self._orbits(self.major_semi_axes_m(speed))
            last = self._last
        if not self._points:
            return self._orbits(self.major_semi_axes_m(speed))
        # the usual sample: the last sample's interval and one unbalance set, as amplitudes() and
        # major_semi_axes_m() compute it (the same operations), per element
        _, (s0, s1, s2, s3), (i0, i1, i2, i3) = last
        d0, d1, d2, d3 = speed - s0, speed - s1, speed - s2, speed - s3
        w0, w1, w2, w3 = d1 * d2 * d3 * i0, d0 * d2 * d3 * i1, d0 * d1 * d3 * i2, d0 * d1 * d2 * i3
        out = []
        for element, index, node, clearance, (a, b, c, d), (e, f, g, h) in self._points:
            x = a * w0 + b * w1 + c * w2 + d * w3
            iy = 1j * (e * w0 + f * w1 + g * w2 + h * w3)
            major = (abs(x + iy) + abs(x - iy)) * 0.5
            orbit = _ORBIT()  # value_of, inlined (one per element and sample)
            orbit.element = element
            orbit.index = index
            orbit.node = node
            orbit.major_semi_axis_m = major
            orbit.running_clearance_m = clearance
            orbit.clearance_fraction = major / clearance
            orbit.__class__ = ElementOrbit
            out.append(orbit)
        return tuple(out)

    def _orbits(self, major: list[float]) -> tuple[ElementOrbit, ...]:
        """Every element's orbit from the major semi-axes at the element nodes (rows)."""
        out = []
        for (element, index, node, clearance), row in zip(self.elements, self._rows):
            a = major[row]
            orbit = _ORBIT()  # value_of, inlined
            orbit.element = element
            orbit.index = index
            orbit.node = node
            orbit.major_semi_axis_m = a
            orbit.running_clearance_m = clearance
            orbit.clearance_fraction = a / clearance
            orbit.__class__ = ElementOrbit
            out.append(orbit)
        return tuple(out)

    def prefetch(self, speed: float, rising: bool) -> bool:
        """Solve one grid speed the next samples will need (the trend's way first); False if none is
        missing. Idle time only: the values do not depend on when they were solved."""
        if speed < MIN_GRID_SPEED_RAD_S:
            return False
        k = self.index(speed)
        order = (k + 3, k - 2) if rising else (k - 2, k + 3)
        for j in (k - 1, k, k + 1, k + 2, *order):
            if j not in self._grid and self.grid_speed(j) > self._min_speed * 1.0001:
                try:
                    self.solved(j)
                except ModelNotApplicable:
                    return False
                return True
        return False


def rub_wants(
    orbits: tuple[ElementOrbit, ...], case: CaseRun, mon: MonitorConfig, alerts: AlertBook, wants: Wants
) -> None:
    """SEAL_RUB_RISK for the case while a seal's orbit is above the limit (kept up until every seal
    is RUB_HYSTERESIS below it); one alert per case, naming the seal nearest a rub."""
    if not case.orbits.seals:
        return
    limit = mon.max_seal_clearance_fraction
    key = case.rub_key
    threshold = limit - RUB_HYSTERESIS if key in alerts.active else limit
    worst: ElementOrbit | None = None
    for orbit in orbits:
        fraction = orbit.clearance_fraction
        if orbit.element == "seal" and fraction > threshold and (worst is None or fraction > worst.clearance_fraction):
            worst = orbit
    if worst is None:
        return
    of_case = case.of_case

    def text(o: ElementOrbit = worst) -> str:
        more = sum(1 for x in orbits if x.element == "seal" and x.clearance_fraction > limit and x is not o)
        others = f"; {more} more seal{'s' if more > 1 else ''} above the limit" if more else ""
        return (
            f"predicted 1x orbit at seal {o.index} (node {o.node}) {o.major_semi_axis_m * 1e6:.0f} um is"
            f" {o.clearance_fraction * 100:.1f} % of its running clearance {o.running_clearance_m * 1e6:.0f} um"
            f" (limit {limit * 100:g} %{of_case}){others}"
        )

    alerts.want(
        wants,
        key,
        (Concern.PROXIMITY, "SEAL_RUB_RISK", Level.WARN),
        text,
        margin_pct=worst.clearance_fraction * 100.0,
        required_margin_pct=limit * 100.0,
    )
