"""Immutable outputs of the monitor engine: one MonitorState per accepted sample, Alerts on changes.

These are the contract between the engine and every edge (ROS node, recorder, replay, reports).
Units: speeds rad/s, times s (stamps ns), margins in percent of the running speed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

from rotor_monitor.physics.types import BearingCoefficients, CriticalSpeed, Mode


class Level(IntEnum):
    """Levels as diagnostic_msgs/DiagnosticStatus knows them (OK, WARN, ERROR, STALE)."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


class Concern:
    """The independent concerns the monitor reports on (one diagnostics status each)."""

    PROXIMITY = "critical_speed_proximity"
    STABILITY = "stability"
    SPEED_INPUT = "speed_input"
    CONDITION = "rotor_condition"  # probes' vectors against the model (engine/condition.py)


@dataclass(frozen=True, slots=True)
class CriticalProximity:
    """A critical speed seen from the running speed, with the API 684 margins."""

    critical: CriticalSpeed
    order_label: str
    required_margin_pct: float  # 0 when the critical is critically damped (AF < 2.5)
    actual_margin_pct: float  # |speed - critical| / speed * 100
    side: str  # "below" or "above" the running speed


@dataclass(frozen=True, slots=True)
class ModeView:
    """A mode at the running speed, seen against the nearest watched order line."""

    mode: Mode
    nearest_order: float
    order_separation_pct: float  # |f - n speed| / (n speed) * 100


@dataclass(frozen=True, slots=True)
class ElementOrbit:
    """The predicted 1x unbalance orbit at one bearing or seal at the running speed
    (:mod:`rotor_monitor.engine.orbits`)."""

    element: str  # "bearing" or "seal"
    index: int  # its position in rotor.bearings or rotor.seals
    node: int
    major_semi_axis_m: float
    running_clearance_m: float  # radial, in this case (NaN for an element without one: linear, table)
    clearance_fraction: float  # major_semi_axis_m / running_clearance_m (NaN without a clearance)


@dataclass(frozen=True, slots=True)
class CaseState:
    """One governing clearance case at the running speed: its nearest criticals with their margins,
    its modes nearest the watched order lines, its least log decrement and onset, its orbits."""

    name: str
    critical_below: CriticalProximity | None
    critical_above: CriticalProximity | None
    nearest_modes: tuple[ModeView, ...]  # empty where the model does not apply
    min_log_decrement: float  # NaN where the model does not apply
    instability_onset_rad_s: float  # NaN when none in range
    orbits: tuple[ElementOrbit, ...]  # every bearing, then every seal (empty where the model does not apply)


@dataclass(frozen=True)
class Alert:
    """One alert raised, changed or cleared (``active`` False, level OK when cleared)."""

    stamp_ns: int
    concern: str
    code: str
    level: Level
    active: bool
    message: str
    speed_rad_s: float
    critical: CriticalSpeed | None = None
    mode: Mode | None = None
    margin_pct: float = float("nan")
    required_margin_pct: float = float("nan")
    time_to_critical_s: float = float("nan")
    dwell_s: float = 0.0


@dataclass(frozen=True)
class Rejection:
    """A sample the engine refused; counted by kind and reported, never raised."""

    stamp_ns: int
    value: float
    kind: str  # nan, infinite, over_range, time_backwards, duplicate, ...
    reason: str


@dataclass(frozen=True, slots=True)
class MonitorState:
    """What the monitor knows after one accepted speed sample."""

    stamp_ns: int
    speed_raw_rad_s: float
    speed_filtered_rad_s: float
    acceleration_rad_s2: float
    model_applies: bool
    model_note: str
    bearings: tuple[BearingCoefficients, ...]
    nearest_modes: tuple[ModeView, ...]  # nearest the watched order lines first
    critical_below: CriticalProximity | None
    critical_above: CriticalProximity | None
    min_log_decrement: float
    instability_onset_rad_s: float  # NaN when none in range
    level: Level
    levels: dict[str, Level]  # per concern (Concern.*)
    active_alerts: tuple[Alert, ...]
    events: tuple[Alert, ...] = field(default=())  # alerts raised/changed/cleared by this sample
    samples_accepted: int = 0
    samples_rejected: int = 0
    #: every governing case, the first one's values as above (the top-level fields are the first case's)
    cases: tuple[CaseState, ...] = field(default=())
