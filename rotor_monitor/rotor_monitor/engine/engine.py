"""The monitor engine: one speed sample in, one immutable MonitorState out.

Pure Python and numpy (no ROS), so the live node, the offline replay and the command line run the
same code and give the same answers. At start-up it computes, for every governing clearance case
(:mod:`.cases`), the Campbell diagram and the critical speeds over the configured range once; at every
accepted sample, for every such case, it takes the roots of the rotor model
at the (low-pass filtered) sample speed from a certified speed window (:mod:`.spectrum`), choosing
the modes a state carries once per window where that is certified (:mod:`.selection`), or solves the
model exactly where no window is; each case's criticals and modes raise their own alerts, and the
state carries the first case's. Deterministic: time comes only from the sample stamps, so the same
samples with the same config give bit-identical states.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from rotor_monitor.config import Config
from rotor_monitor.engine.alerts import STALE_KEY, AlertBook, Want, Wants, cleared
from rotor_monitor.engine.cases import CaseRun, campbell_of, required_margins, watch_case
from rotor_monitor.engine.cases import rpm as _rpm
from rotor_monitor.engine.condition import ConditionState, ConditionTracker, VibrationInput
from rotor_monitor.engine.orbits import rub_wants
from rotor_monitor.engine.proximity import Proximity, nearest_criticals
from rotor_monitor.engine.selection import Picked, SelectionRule
from rotor_monitor.engine.signal import NS, SpeedFilter, Trend
from rotor_monitor.engine.stability import Stability
from rotor_monitor.engine.state import (
    Alert,
    CaseState,
    Concern,
    ElementOrbit,
    Level,
    MonitorState,
    Rejection,
)
from rotor_monitor.errors import ModelNotApplicable
from rotor_monitor.physics.rotor import RotorModel, unsolvable_as_error
from rotor_monitor.physics.types import BearingCoefficients, builder

#: ``value_of`` inlined on the per-sample path: a state and a case state are built as these, then given
#: their class (:func:`~rotor_monitor.physics.types.builder`), without a Python call per value object
_STATE, _CASE = builder(MonitorState), builder(CaseState)


class MonitorEngine:
    """Critical-speed proximity and stability monitor for one rotor.

    ``process`` takes one sample (stamp in ns, speed in rad/s) and returns a MonitorState, or a
    Rejection for a bad sample; it never raises for any sample. ``declare_stale`` lets a live caller
    report a silent input before the next sample arrives.
    """

    def __init__(self, config: Config, *, model: RotorModel | None = None) -> None:
        self.config = config
        mon = config.monitor
        self._mon = mon
        high = config.analysis.speed_range_rad_s[1]
        self.max_speed_rad_s = mon.max_speed_rad_s if mon.max_speed_rad_s is not None else 2.0 * high
        self._finite_max_speed = min(self.max_speed_rad_s, sys.float_info.max)
        self._timeout_ns = int(mon.stale_timeout_s * NS)
        self._orders = np.array([w.order for w in mon.watched_orders], dtype=float)
        self._rule = SelectionRule(tuple(self._orders.tolist()), mon.nearest_modes, mon.excitation_band_pct)
        named = len(config.governing_cases) > 1
        with unsolvable_as_error(repr(config.source_path or config.rotor.name)):
            #: every governing case, evaluated at every sample; the first one's is the state's model
            self.cases = tuple(
                CaseRun(
                    config,
                    config.case(name),
                    self._rule,
                    self._orders,
                    self.max_speed_rad_s,
                    model=model if k == 0 else None,
                    tag=() if k == 0 else (name,),
                    named=named,
                )
                for k, name in enumerate(config.governing_cases)
            )
        primary = self._primary = self.cases[0]
        self._others = self.cases[1:]
        self.case = primary.case
        self.model = primary.model
        self.campbell = primary.campbell
        self.spectrum = primary.spectrum
        self.instability_onset_rad_s = primary.instability_onset_rad_s
        self.watched_criticals = primary.watched_criticals
        # the model applies where every governing case's does (their bearings are the same)
        self.min_model_speed_rad_s = max(c.min_model_speed_rad_s for c in self.cases)
        #: the condition concern (issue 18), where the rotor config has probes: their 1x vectors
        #: against every governing case, the balance plane where the orbits put the grade unbalance
        self.condition = (
            ConditionTracker(config, tuple((c.case.name, c.model) for c in self.cases), primary.orbits.sets[0][0].node)
            if config.rotor.probes
            else None
        )
        self._acceleration = 0.0  # the trend at the last accepted sample (for the condition concern)
        #: below this filtered speed a sample ends the condition's open run-down (-inf: no probes)
        self._condition_floor_rad_s = self.condition.floor_rad_s if self.condition is not None else -math.inf
        self._trend = Trend(mon.trend_window_s)
        self._alerts = AlertBook(int(mon.debounce_s * NS))
        self._proximity = Proximity(mon, self._alerts)
        self._stability = Stability(mon, self._alerts)
        self._rejections: dict[str, int] = {}
        self._rejected = 0  # sum of _rejections
        self._accepted = 0
        self._last_stamp_ns: int | None = None
        self._speed_filter = SpeedFilter(mon.speed_filter_time_constant_s)
        self._stale = False
        self._last_reject_ns: int | None = None
        self._campbell_cases: tuple[tuple[str, bool, object, list[float]], ...] | None = None

    # ------------------------------------------------------------------ queries

    def campbell_cases(self) -> tuple[tuple[str, bool, object, list[float]], ...]:
        """Every clearance case of the config, in its order: (name, governing, Campbell diagram, the
        larger API 684 margin per critical speed). The governing ones are the engine's own; the others
        are computed on the first call (start-up work of the Campbell message) and kept."""
        if self._campbell_cases is None:
            runs = {run.case.name: run for run in self.cases}
            out = []
            for case in self.config.cases:
                run = runs.get(case.name)
                if run is not None:
                    campbell, watched = run.campbell, run.watched_criticals
                else:
                    with unsolvable_as_error(f"case {case.name!r}"):
                        model = RotorModel.from_config(self.config.rotor, case=case)
                        campbell = campbell_of(model, self.config)
                        watched = watch_case(model, campbell, self._mon, self.max_speed_rad_s)
                out.append((case.name, run is not None, campbell, required_margins(watched, campbell)))
            self._campbell_cases = tuple(out)
        return self._campbell_cases

    def levels(self) -> dict[str, Level]:
        """Current level per concern (max over that concern's active alerts)."""
        return dict(self._alerts.now()[1])

    def level(self) -> Level:
        return self._alerts.now()[2]

    def active_alerts(self) -> tuple[Alert, ...]:
        return self._alerts.now()[0]

    def rejection_counts(self) -> dict[str, int]:
        return dict(self._rejections)

    @property
    def samples_accepted(self) -> int:
        return self._accepted

    @property
    def samples_rejected(self) -> int:
        return self._rejected

    # ------------------------------------------------------------------ input

    def _validate(self, stamp_ns: object, speed: object, last_stamp_ns: int | object | None = ...) -> Rejection | None:
        last = self._last_stamp_ns if last_stamp_ns is ... else last_stamp_ns
        try:
            stamp = int(stamp_ns)  # type: ignore[call-overload]
            if stamp != stamp_ns or isinstance(stamp_ns, bool):
                raise TypeError
        except (TypeError, ValueError, OverflowError):
            return Rejection(-1, math.nan, "bad_timestamp", f"timestamp {stamp_ns!r} is not an integer in ns")
        try:
            value = float(speed)  # type: ignore[arg-type]
        except (TypeError, ValueError, OverflowError):
            return Rejection(stamp, math.nan, "not_a_number", f"speed {speed!r} is not a number")
        if not 0 <= stamp < 2**63:
            return Rejection(stamp, value, "bad_timestamp", f"timestamp {stamp} ns is outside 0..2^63")
        if math.isnan(value):
            return Rejection(stamp, value, "nan", "speed is NaN")
        if math.isinf(value):
            return Rejection(stamp, value, "infinite", "speed is infinite")
        if abs(value) > self.max_speed_rad_s:
            return Rejection(
                stamp, value, "over_range", f"|speed| {value:g} rad/s above the limit {self.max_speed_rad_s:g} rad/s"
            )
        if last is not None:
            if stamp < last:  # type: ignore[operator]
                return Rejection(stamp, value, "time_backwards", f"timestamp {stamp} ns before {last} ns")
            if stamp == last:
                return Rejection(stamp, value, "duplicate", f"timestamp {stamp} ns repeated")
        return None

    def process(self, stamp_ns: int, speed_rad_s: float) -> MonitorState | Rejection:
        """Feed one sample; return its state, or a Rejection (counted) for a bad sample."""
        last = self._last_stamp_ns
        if (  # the usual sample, accepted without _validate: the same answer, sooner
            type(stamp_ns) is int
            and type(speed_rad_s) is float
            and last is not None
            and last < stamp_ns < 2**63
            and abs(speed_rad_s) <= self._finite_max_speed  # False for NaN and infinity
        ):
            if stamp_ns - last <= self._timeout_ns and not self._stale:  # ... and no restart
                self._last_stamp_ns = stamp_ns
                self._accepted += 1
                filtered = self._speed_filter.step(speed_rad_s, stamp_ns - last, False)
                acceleration = self._acceleration = self._trend.add(stamp_ns, filtered)
                if filtered < self._condition_floor_rad_s:
                    self.condition.below_floor(stamp_ns)  # type: ignore[union-attr]  # a run-down ended here
                return self._evaluate(stamp_ns, speed_rad_s, filtered, acceleration, [])
            stamp, raw = stamp_ns, speed_rad_s
        else:
            rejection = self._validate(stamp_ns, speed_rad_s)
            if rejection is not None:
                self._rejections[rejection.kind] = self._rejections.get(rejection.kind, 0) + 1
                self._rejected += 1
                self._last_reject_ns = self._last_stamp_ns if self._last_stamp_ns is not None else 0
                return rejection
            stamp, raw = int(stamp_ns), float(speed_rad_s)
        events: list[Alert] = []
        gap = None if last is None else stamp - last
        timeout_ns = self._timeout_ns
        # the filter and the trend start afresh at the first sample, after a stale spell, after a gap
        restart = self._stale or gap is None or gap > timeout_ns
        if restart:
            if gap is not None and gap > timeout_ns and not self._stale:
                events.extend(self._set_stale(last + timeout_ns))  # type: ignore[operator]
            if self._stale:
                events.extend(self._clear_stale(stamp))
            self._trend.reset()
        self._last_stamp_ns = stamp
        self._accepted += 1
        filtered = self._speed_filter.step(raw, gap, restart)
        acceleration = self._trend.add(stamp, filtered)
        self._acceleration = acceleration
        if filtered < self._condition_floor_rad_s:
            self.condition.below_floor(stamp)  # type: ignore[union-attr]  # a run-down ended: take_pending()
        return self._evaluate(stamp, raw, filtered, acceleration, events)

    def process_vibration(self, vector: VibrationInput) -> ConditionState | Rejection | None:
        """Feed one probe's vector (in its order among the speed samples): a ConditionState when the
        rotor's condition changed (:mod:`.condition`), a Rejection (counted) for a bad one or when
        the config has no probes, else None. Never raises for any vector."""
        condition = self.condition
        if condition is None:
            return Rejection(-1, math.nan, "no_probes", "the rotor config has no probes (rotor.probes)")
        speed = self._speed_filter.value
        return condition.add(vector, math.nan if speed is None or self._stale else speed, self._acceleration)

    # ------------------------------------------------------------------ idle time

    def work(self) -> bool:
        """Spend idle time: one step (about one eigen-solve) of building the speed window next to the
        last sample's, the way the speed trend heads first; False when there is nothing to build.

        A caller with nothing else to do (the node between samples) calls this; the states do not
        depend on whether or when it does (a window is a function of the speed only), only the cost
        of the sample that enters a new window does.
        """
        return any(case.work() for case in self.cases)  # the first governing case's windows first

    def check_stale(self, now_ns: int) -> tuple[Alert, ...]:
        """Raise STALE if no sample arrived for the stale timeout before ``now_ns`` (the samples' time
        base): :meth:`declare_stale` when the stamps say so."""
        if self._last_stamp_ns is None or now_ns - self._last_stamp_ns <= self.stale_timeout_ns:
            return ()
        return self.declare_stale()

    @property
    def stale_timeout_ns(self) -> int:
        """``monitor.stale_timeout_s`` in ns, as every staleness rule of the engine uses it."""
        return self._timeout_ns

    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the last accepted sample (ns), None before the first."""
        return self._last_stamp_ns

    @property
    def stale(self) -> bool:
        """Whether the input is stale now (declared, and no accepted sample since)."""
        return self._stale

    def stale_before(self, stamp_ns: object, speed_rad_s: object) -> bool:
        """Whether ``process(stamp_ns, speed_rad_s)`` would accept this sample after a silence longer
        than the stale timeout that nobody declared yet (then it would raise STALE itself)."""
        last = self._last_stamp_ns
        if self._stale or last is None:
            return False
        if type(stamp_ns) is int and stamp_ns - last <= self.stale_timeout_ns:
            return False  # the usual answer, without validating the sample twice
        if self._validate(stamp_ns, speed_rad_s) is not None:
            return False
        return int(stamp_ns) - last > self.stale_timeout_ns  # type: ignore[call-overload]

    def declare_stale(self) -> tuple[Alert, ...]:
        """The input is stale: no sample for the stale timeout after the last accepted one.

        The caller judges that (a live node by its clock, after taking every queued sample; a replay
        from the bag); the alert is stamped last sample + timeout whatever the caller's clock, so the
        same decision after the same sample gives the same alert. No-op before the first sample or
        when already stale. The next accepted sample clears it and restarts the filter and trend.
        """
        if self._stale or self._last_stamp_ns is None:
            return ()
        return tuple(self._set_stale(self._last_stamp_ns + self.stale_timeout_ns))

    # ------------------------------------------------------------------ internals

    def _set_stale(self, stamp: int) -> list[Alert]:
        self._stale = True
        alert = Alert(
            stamp_ns=stamp,
            concern=Concern.SPEED_INPUT,
            code="STALE_INPUT",
            level=Level.STALE,
            active=True,
            message=f"no speed sample for {self._mon.stale_timeout_s:g} s",
            speed_rad_s=self._speed_filter.value if self._speed_filter.value is not None else math.nan,
        )
        self._alerts.put(STALE_KEY, alert)
        return [alert]

    def _clear_stale(self, stamp: int) -> list[Alert]:
        self._stale = False
        old = self._alerts.pop(STALE_KEY)
        if old is None:
            return []
        return [cleared(old, stamp, "speed samples resumed")]

    def _evaluate(self, stamp: int, raw: float, speed: float, acceleration: float, events: list[Alert]) -> MonitorState:
        mon = self._mon
        wants: Wants = {}
        modes: Picked | None = None
        applies = False
        bearings: tuple[BearingCoefficients, ...] = ()
        note = ""
        if speed > 0.0 and speed >= self.min_model_speed_rad_s:  # above slow roll, forward: the usual sample
            try:
                modes, bearings = self._primary.modes_at(speed)
                applies = True
            except ModelNotApplicable as exc:
                note = f"model does not apply: {exc}"
        elif speed < -mon.reverse_rotation_threshold_rad_s:  # (a threshold >= 0: never a speed solved)
            note = "reverse rotation: the model covers forward spin only"
            wants[("input", "reverse")] = Want(
                Concern.SPEED_INPUT,
                "REVERSE_ROTATION",
                Level.WARN,
                f"reverse rotation at {speed:.1f} rad/s ({_rpm(speed):.0f} rpm): check valve / driven backwards?",
            )
        elif abs(speed) <= mon.reverse_rotation_threshold_rad_s:
            note = "standstill"
        else:
            note = (
                f"slow roll: below {self.min_model_speed_rad_s:.2f} rad/s the bearing film cannot carry the"
                " static load, the model does not apply"
            )
        if self._last_reject_ns is not None and stamp - self._last_reject_ns <= mon.bad_sample_hold_s * NS:
            counts = ", ".join(f"{k} {v}" for k, v in sorted(self._rejections.items()))
            wants[("input", "bad")] = Want(
                Concern.SPEED_INPUT, "BAD_SAMPLES", Level.WARN, f"bad speed samples rejected ({counts})"
            )

        rising = acceleration >= 0.0 if applies else None
        primary = self._primary
        primary.rising = rising
        alerts = self._alerts
        case_states = []
        if applies:
            proximity, stability = self._proximity, self._stability
            proximity.wants(primary, stamp, speed, acceleration, wants)
            min_logdec, views = stability.wants(primary, speed, modes, wants)
            orbits = primary.orbits.at(speed)
            rub_wants(orbits, primary, mon, alerts, wants)
            case_states.append(self._case_state(primary, speed, views, min_logdec, orbits))
            for case in self._others:  # every other governing case: its own alerts
                case.rising = rising
                try:
                    picked, _ = case.modes_at(speed)
                except ModelNotApplicable:  # (the same bearings: not where the first case's applies)
                    case.reset_tracks()
                    case_states.append(self._case_state(case, speed, (), math.nan, ()))
                    continue
                proximity.wants(case, stamp, speed, acceleration, wants)
                logdec, case_views = stability.wants(case, speed, picked, wants)
                case_orbits = case.orbits.at(speed)
                rub_wants(case_orbits, case, mon, alerts, wants)
                case_states.append(self._case_state(case, speed, case_views, logdec, case_orbits))
        else:
            for case in self.cases:
                case.rising = rising
                case.reset_tracks()
                case_states.append(self._case_state(case, speed, (), math.nan, ()))
            min_logdec, views = math.nan, ()
        if wants or alerts.active:
            events.extend(alerts.reconcile(stamp, speed, wants))
        first = case_states[0]
        active, levels, level = alerts.now()
        state = _STATE()  # value_of, inlined: the one state of every sample
        state.stamp_ns = stamp
        state.speed_raw_rad_s = raw
        state.speed_filtered_rad_s = speed
        state.acceleration_rad_s2 = acceleration
        state.model_applies = applies
        state.model_note = note
        state.bearings = bearings
        state.nearest_modes = views
        state.critical_below = first.critical_below  # the state's own fields are the first case's
        state.critical_above = first.critical_above
        state.min_log_decrement = min_logdec
        state.instability_onset_rad_s = self.instability_onset_rad_s
        state.level = level
        state.levels = dict(levels)
        state.active_alerts = active
        state.events = tuple(events)
        state.samples_accepted = self._accepted
        state.samples_rejected = self._rejected
        state.cases = tuple(case_states)
        state.__class__ = MonitorState
        return state  # type: ignore[no-any-return]

    @staticmethod
    def _case_state(
        case: CaseRun, speed: float, views: tuple, min_logdec: float, orbits: tuple[ElementOrbit, ...]
    ) -> CaseState:
        below, above = nearest_criticals(case, speed) if speed > 0.0 else (None, None)
        state = _CASE()  # value_of, inlined: one per governing case and sample
        state.name = case.case.name
        state.critical_below = below
        state.critical_above = above
        state.nearest_modes = views
        state.min_log_decrement = min_logdec
        state.instability_onset_rad_s = case.instability_onset_rad_s
        state.orbits = orbits
        state.__class__ = CaseState
        return state  # type: ignore[no-any-return]


def _nan_if_none(value: float | None) -> float:
    return math.nan if value is None else float(value)
