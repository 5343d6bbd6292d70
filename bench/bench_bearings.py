"""Per-call cost of a film bearing's coefficients() on the default rotor, beside a bare baseline.

Run: bench/run bearings   (or .venv/bin/python bench/bench_bearings.py [--calls N])
Aim (issue text): well under 50 us per bearing, so the monitor can re-solve at 1 kHz.
Baseline: building the two read-only 2x2 arrays every result carries (the floor of any model).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import summary_us, time_calls
from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.physics.rotor import RotorModel
from rotor_monitor.physics.types import frozen_array


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--calls", type=int, default=5000)
    args = parser.parse_args(argv)
    model = RotorModel.from_config(load_config(default_config_path()).rotor)
    bearing, load = model.bearings[0], model.static_bearing_loads_n()[0]
    speeds = iter(np.random.default_rng(1).uniform(10.0, 300.0, args.calls + 100).tolist())
    film = time_calls(lambda: bearing.coefficients(next(speeds), load), args.calls)
    base = time_calls(
        lambda: (frozen_array(((1.0, 2.0), (3.0, 4.0))), frozen_array(((1.0, 2.0), (3.0, 4.0)))), args.calls
    )
    print(f"{bearing.model}.coefficients, {args.calls} speeds 10..300 rad/s: {summary_us(film)}")
    print(f"baseline: two frozen 2x2 arrays            : {summary_us(base)}")
    print(f"ratio (median film / median baseline): {np.median(film) / np.median(base):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
