"""RotorState CDR per sample: the fast encoder (rotor_monitor.ros.state_cdr) beside convert + rclpy.

The states are real engine output (a 100 Hz run-up through the 1x critical: bearings, modes,
criticals and alerts as the node sees them). Each round times one pass over all states with each
method, the methods interleaved so that a noisy neighbour hits both alike; figures are medians over
rounds of the per-state time, the ratio is the median of the per-round ratios. Aim: < 15 us per
state on a quiet machine.

    .venv/bin/python bench/bench_cdr.py [--rounds 15]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from rclpy.serialization import serialize_message

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.engine.engine import MonitorEngine
from rotor_monitor.engine.state import MonitorState
from rotor_monitor.ros import convert
from rotor_monitor.ros.state_cdr import alert_cdr, rotor_state_cdr

FRAME_ID = "rotor"
QUIET_CONVERT_SERIALIZE_US = 55.0  # convert + serialize_message per RotorState on a quiet machine (issue text)


def _states() -> tuple[list[MonitorState], list[tuple[object, int, str]]]:
    config = load_config(default_config_path())
    engine = MonitorEngine(config)
    labels = {w.order: w.label for w in config.monitor.watched_orders}
    states, alerts = [], []
    t0 = 1_765_670_400_000_000_000
    for k in range(400):  # 0 -> 180 rad/s in 3 s, then 1 s at 180 rad/s
        result = engine.process(t0 + k * 10_000_000, min(180.0, 0.6 * k))
        if isinstance(result, MonitorState):
            states.append(result)
            for a in result.events:
                alerts.append((a, int(result.level), labels.get(a.critical.order, "") if a.critical else ""))
    return states, alerts


def _per_item_us(fn, items: list) -> float:
    t0 = time.perf_counter()
    for item in items:
        fn(item)
    return (time.perf_counter() - t0) / len(items) * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args(argv)
    states, alerts = _states()
    methods = {
        "fast encoder rotor_state_cdr": lambda s: rotor_state_cdr(s, FRAME_ID),
        "convert.rotor_state_msg + serialize_message": lambda s: serialize_message(
            convert.rotor_state_msg(s, FRAME_ID)
        ),
        "  of which convert.rotor_state_msg": lambda s: convert.rotor_state_msg(s, FRAME_ID),
    }
    alert_methods = {
        "fast encoder alert_cdr": lambda a: alert_cdr(a[0], a[1], a[2], FRAME_ID),
        "convert.alert_msg + serialize_message": lambda a: serialize_message(
            convert.alert_msg(a[0], a[1], a[2], FRAME_ID)
        ),
    }
    for fn in (*methods.values(), *alert_methods.values()):  # warm up (imports, caches)
        _per_item_us(fn, states[:20] if fn in methods.values() else alerts)
    times = {name: [] for name in (*methods, *alert_methods)}
    for _ in range(args.rounds):
        for name, fn in methods.items():
            times[name].append(_per_item_us(fn, states))
        for name, fn in alert_methods.items():
            times[name].append(_per_item_us(fn, alerts * 10))
    fast, slow = times["fast encoder rotor_state_cdr"], times["convert.rotor_state_msg + serialize_message"]
    with_modes = sum(1 for s in states if s.nearest_modes)
    print(
        f"RotorState: {len(states)} engine states ({with_modes} with modes and bearings), "
        f"{np.mean([len(rotor_state_cdr(s, FRAME_ID)) for s in states]):.0f} B mean, frame_id {FRAME_ID!r}"
    )
    for name in methods:
        print(f"  {name:44s}: {np.median(times[name]):7.2f} us/state (median of {args.rounds} rounds)")
    ratios = np.array(slow) / np.array(fast)
    print(f"  ratio convert+serialize / fast            : {np.median(ratios):7.2f}x")
    afast, aslow = times["fast encoder alert_cdr"], times["convert.alert_msg + serialize_message"]
    print(f"Alert: {len(alerts)} engine alerts")
    for name in alert_methods:
        print(f"  {name:44s}: {np.median(times[name]):7.2f} us/alert")
    print(f"  ratio convert+serialize / fast            : {np.median(np.array(aslow) / np.array(afast)):7.2f}x")
    # The machine is shared: besides the figure measured now, what the same-run ratio means against
    # convert+serialize's ~55 us per state on a quiet machine.
    quiet = QUIET_CONVERT_SERIALIZE_US / float(np.median(ratios))
    verdict = "meets" if min(float(np.median(fast)), quiet) < 15.0 else "above"
    print(
        f"aim < 15 us per RotorState on a quiet machine: {verdict} ({np.median(fast):.1f} us measured now; "
        f"{quiet:.1f} us at the same-run ratio with convert+serialize at a quiet {QUIET_CONVERT_SERIALIZE_US:.0f} us)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
