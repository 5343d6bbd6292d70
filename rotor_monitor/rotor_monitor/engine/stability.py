"""Stability: the damping of the modes a state carries, and the onset of instability.

Per case: UNSTABLE (ERROR) when the least-damped mode over all modes has a negative log decrement,
LOW_DAMPING (WARN) when the weakest forward mode near a watched order line is below
``monitor.min_log_decrement``, INSTABILITY_ONSET_NEAR (WARN) when the case's onset speed lies within
``monitor.stability_onset_margin_pct`` above the running speed.
"""

from __future__ import annotations

import math
from functools import partial

from rotor_monitor.config import MonitorConfig
from rotor_monitor.engine.alerts import AlertBook, Want, Wants
from rotor_monitor.engine.cases import CaseRun, rpm
from rotor_monitor.engine.selection import Picked
from rotor_monitor.engine.state import Concern, Level, ModeView
from rotor_monitor.physics.types import Mode

_rpm = rpm
ERROR, WARN = Level.ERROR, Level.WARN


class Stability:
    """The stability alerts a sample asks for, per case (``mon``: the thresholds; ``alerts``: the
    engine's alert book)."""

    def __init__(self, mon: MonitorConfig, alerts: AlertBook) -> None:
        self.mon = mon
        self.alerts = alerts

    def wants(
        self, case: CaseRun, speed: float, picked: Picked | None, wants: Wants
    ) -> tuple[float, tuple[ModeView, ...]]:
        """The stability alerts the carried modes ask for; (least log decrement, views nearest the
        watched order lines)."""
        if picked is None:
            return math.nan, ()
        mon, alerts = self.mon, self.alerts
        keys = case.stability_keys
        least_log_decrement = picked.least_log_decrement
        if least_log_decrement < 0.0:
            key = keys["unstable"]
            if not alerts.keep(wants, key, "UNSTABLE", ERROR):
                least = picked.least
                wants[key] = Want(
                    Concern.STABILITY, "UNSTABLE", ERROR, partial(_unstable_text, least, case.of_case), mode=least
                )
        onset = case.instability_onset_rad_s
        if math.isfinite(onset) and speed < onset <= speed * (1 + mon.stability_onset_margin_pct / 100):
            key = keys["onset"]
            if not alerts.keep(wants, key, "INSTABILITY_ONSET_NEAR", WARN):
                wants[key] = Want(
                    Concern.STABILITY,
                    "INSTABILITY_ONSET_NEAR",
                    WARN,
                    partial(_onset_text, onset, speed, case.of_case),
                    margin_pct=(onset - speed) / speed * 100.0,
                    required_margin_pct=mon.stability_onset_margin_pct,
                )
        weakest = picked.weakest
        if weakest is not None and 0.0 <= weakest.log_decrement < mon.min_log_decrement:
            key = keys["low_damping"]
            if not alerts.keep(wants, key, "LOW_DAMPING", WARN):
                wants[key] = Want(
                    Concern.STABILITY,
                    "LOW_DAMPING",
                    WARN,
                    partial(_low_damping_text, weakest, case.of_case, mon.min_log_decrement),
                    mode=weakest,
                )
        return least_log_decrement, picked.nearest  # (a float: -2 pi Re / Im)


# the alerts' texts, made only when an alert is raised or changed (``of``: the case's ", case ..." or "")


def _unstable_text(least: Mode, of: str) -> str:
    return (
        f"unstable {least.whirl.value} mode {least.frequency_rad_s:.1f} rad/s (branch {least.branch}{of}):"
        f" log decrement {least.log_decrement:.3f} < 0"
    )


def _onset_text(onset: float, speed: float, of: str) -> str:
    return (
        f"onset of instability at {onset:.1f} rad/s ({_rpm(onset):.0f} rpm{of}) is"
        f" {(onset - speed) / speed * 100:.1f} % above the running speed"
    )


def _low_damping_text(weakest: Mode, of: str, limit: float) -> str:
    return (
        f"forward mode {weakest.frequency_rad_s:.1f} rad/s (branch {weakest.branch}{of}) near a watched"
        f" order line has log decrement {weakest.log_decrement:.3f} < {limit:g}"
    )
