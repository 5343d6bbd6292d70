"""Critical-speed proximity: the running speed against each watched critical's API 684 bands.

Per critical of a case: inside the required margin ERROR (CRITICAL_PROXIMITY, CRITICAL_DWELL after
the dwell limit), in the early-warning band WARN (CRITICAL_NEAR), heading into the ERROR band within
the prediction horizon WARN (CRITICAL_APPROACH), and a CRITICAL_TRANSIT event when the speed leaves
the bands on the other side; with hysteresis on leaving a band. Speeds in rad/s, margins in percent
of the running speed, stamps in ns.
"""

from __future__ import annotations

from functools import partial

from rotor_monitor.config import MonitorConfig
from rotor_monitor.engine.alerts import AlertBook, Want, Wants
from rotor_monitor.engine.cases import CaseRun, WatchedCritical
from rotor_monitor.engine.signal import NS
from rotor_monitor.engine.state import Concern, CriticalProximity, Level
from rotor_monitor.physics.types import builder

_PROXIMITY = builder(CriticalProximity)  # value_of, inlined (per sample): built as this, then given its class
OK, WARN, ERROR = Level.OK, Level.WARN, Level.ERROR


def nearest_criticals(case: CaseRun, speed: float) -> tuple[CriticalProximity | None, CriticalProximity | None]:
    """The watched critical nearest below (at or under) this speed (rad/s, > 0) and the nearest
    above it, seen from it; None where there is none (the first of equal ones)."""
    low, high, below, above = case._nearest  # (nearest_watched's pair, kept while the speed stays between)
    if not low <= speed < high:
        below, above = case.nearest_watched(speed)
    return (
        None if below is None else _proximity(speed, below, "below", below.margin_if_below_pct),
        None if above is None else _proximity(speed, above, "above", above.margin_if_above_pct),
    )


def _proximity(speed: float, watched: WatchedCritical, side: str, required_pct: float) -> CriticalProximity:
    proximity = _PROXIMITY()  # value_of, inlined
    proximity.critical = critical = watched.critical
    proximity.order_label = watched.label
    proximity.required_margin_pct = required_pct
    proximity.actual_margin_pct = abs(speed - critical.speed_rad_s) / speed * 100.0  # speed > 0
    proximity.side = side
    proximity.__class__ = CriticalProximity
    return proximity  # type: ignore[no-any-return]


class Proximity:
    """The proximity alerts a sample asks for, per case (``mon``: the thresholds; ``alerts``: the
    engine's alert book, whose active alerts a want is checked against)."""

    def __init__(self, mon: MonitorConfig, alerts: AlertBook) -> None:
        self.mon = mon
        self.alerts = alerts

    def wants(
        self,
        case: CaseRun,
        stamp: int,
        speed: float,
        acceleration: float,
        wants: Wants,
    ) -> None:
        mon, alerts = self.mon, self.alerts
        early = mon.early_warning_band_pct
        horizon = mon.prediction_horizon_s
        for watched, track in case.margined:
            c = watched.critical.speed_rad_s
            margin = abs(speed - c) / speed * 100.0  # actual_margin_pct (speed > 0 here)
            required = watched.margin_if_below_pct if c <= speed else watched.margin_if_above_pct
            if track.band == OK and not margin < required and not margin < required + early:
                # outside both bands and was: the band stays OK, no transit, nothing to track; only
                # CRITICAL_APPROACH if the trend reaches the ERROR band within the horizon
                low, high = case.bands[watched.index]
                ttc = time_to_band(speed, acceleration, low, high)
                if ttc is not None and not ttc > horizon:
                    self._approach(case, watched, acceleration, wants, margin, required, ttc)
                continue
            critical = watched.critical
            hyst = mon.hysteresis_pct if track.band > OK else 0.0
            in_error = margin < required + (mon.hysteresis_pct if track.band == ERROR else 0.0)
            in_warn = margin < required + early + hyst
            side = "low" if speed < c else "high"
            previous = track.band
            band = ERROR if in_error else (WARN if in_warn else OK)
            if previous == OK and band > OK:
                track.warn_since_ns = stamp
                track.entry_side = side
                track.error_time_ns = 0
            if band == ERROR and track.error_since_ns is None:
                track.error_since_ns = stamp
            if band != ERROR and track.error_since_ns is not None:
                track.error_time_ns += stamp - track.error_since_ns
                track.error_since_ns = None
            key = case.proximity_keys[watched.index]
            where = case.where[watched.index]
            if band == OK and previous > OK and track.warn_since_ns is not None:
                if side != track.entry_side:
                    error_s = track.error_time_ns / NS
                    band_s = (stamp - track.warn_since_ns) / NS
                    direction = "run-up" if side == "high" else "run-down"
                    wants[case.key("transit", str(watched.index), str(stamp))] = Want(
                        Concern.PROXIMITY,
                        "CRITICAL_TRANSIT",
                        OK,
                        f"{direction} through {where}: {band_s:.1f} s inside the warning band,"
                        f" {error_s:.1f} s inside the required margin",
                        critical=critical,
                        margin_pct=margin,
                        required_margin_pct=required,
                        dwell_s=band_s,
                    )
                track.warn_since_ns = None
                track.entry_side = ""
            track.band = band
            dwell_s = (stamp - track.warn_since_ns) / NS if track.warn_since_ns is not None else 0.0
            moving = "run-up" if acceleration > 0 else "run-down"
            if band == ERROR:
                if dwell_s > mon.dwell_limit_s:
                    code, text = "CRITICAL_DWELL", f"dwelling {dwell_s:.1f} s (limit {mon.dwell_limit_s:g} s) near"
                else:
                    code, text = "CRITICAL_PROXIMITY", f"inside the required margin ({moving}) of"
                if not alerts.keep(wants, key, code, ERROR):
                    wants[key] = Want(
                        Concern.PROXIMITY,
                        code,
                        ERROR,
                        partial(_error_text, text, where, margin, required),
                        critical=critical,
                        margin_pct=margin,
                        required_margin_pct=required,
                        dwell_s=dwell_s,
                    )
            elif band == WARN:
                escalate = dwell_s > mon.dwell_limit_s
                code, level = ("CRITICAL_DWELL", ERROR) if escalate else ("CRITICAL_NEAR", WARN)
                if not alerts.keep(wants, key, code, level):
                    wants[key] = Want(
                        Concern.PROXIMITY,
                        code,
                        level,
                        partial(_warn_text, escalate, dwell_s, mon.dwell_limit_s, where, margin, required),
                        critical=critical,
                        margin_pct=margin,
                        required_margin_pct=required,
                        dwell_s=dwell_s,
                    )
            else:
                low, high = case.bands[watched.index]
                ttc = time_to_band(speed, acceleration, low, high)
                if ttc is not None and not ttc > horizon:
                    self._approach(case, watched, acceleration, wants, margin, required, ttc)

    def _approach(  # noqa: PLR0917
        self,
        case: CaseRun,
        watched: WatchedCritical,
        acceleration: float,
        wants: Wants,
        margin: float,
        required: float,
        ttc: float,
    ) -> None:
        """The CRITICAL_APPROACH want: the speed trend reaches the critical's ERROR band in ``ttc``
        (s, within the prediction horizon; the critical's band OK now)."""
        key = case.proximity_keys[watched.index]
        if not self.alerts.keep(wants, key, "CRITICAL_APPROACH", WARN):
            moving = "run-up" if acceleration > 0 else "run-down"
            wants[key] = Want(
                Concern.PROXIMITY,
                "CRITICAL_APPROACH",
                WARN,
                partial(_approach_text, moving, case.where[watched.index], ttc),
                critical=watched.critical,
                margin_pct=margin,
                required_margin_pct=required,
                time_to_critical_s=ttc,
            )


# the alerts' texts, made only when an alert is raised or changed


def _error_text(text: str, where: str, margin: float, required: float) -> str:
    return f"{text} {where}: margin {margin:.1f} % < required {required:.1f} %"


def _warn_text(  # noqa: PLR0917
    escalate: bool, dwell_s: float, limit_s: float, where: str, margin: float, required: float
) -> str:
    return (
        f"dwelling {dwell_s:.1f} s (limit {limit_s:g} s) in the warning band of" if escalate else "approaching"
    ) + f" {where}: margin {margin:.1f} %, required {required:.1f} %"


def _approach_text(moving: str, where: str, ttc: float) -> str:
    return f"{moving} predicted to reach the required margin of {where} in {ttc:.1f} s"


def time_to_band(speed: float, acceleration: float, low: float, high: float) -> float | None:
    """Time (s) for the speed trend to reach the ERROR band [low, high] (rad/s), if heading there."""
    if acceleration > 0.0 and speed < low:
        return (low - speed) / acceleration
    if acceleration < 0.0 and speed > high:
        return (speed - high) / -acceleration
    return None
