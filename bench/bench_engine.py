"""Per-sample cost of the monitor engine on the default rotor, beside a bare 48x48 eigen-solve.

Run: bench/run engine   (or .venv/bin/python bench/bench_engine.py [--samples N])
Aim (issue 4): median under 1 ms, p99 under 2 ms, so one core follows a 1 kHz speed topic.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import summary_us
from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.engine.engine import MonitorEngine


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=3000)
    args = parser.parse_args(argv)
    config = load_config(default_config_path())
    t0 = time.perf_counter()
    engine = MonitorEngine(config)
    startup = time.perf_counter() - t0
    n = args.samples
    # a 1 kHz run-up from 60 to 240 rad/s with a little noise: crosses the band of the first critical
    rng = np.random.default_rng(3)
    speeds = np.linspace(60.0, 240.0, n) + rng.normal(0.0, 0.2, n)
    stamps = np.arange(n, dtype=np.int64) * 1_000_000
    engine_t = np.empty(n)
    eig_t = np.empty(n)
    eigvals_t = np.empty(n)
    for i in range(n):
        a = engine.model.state_matrix(float(speeds[i]))
        t1 = time.perf_counter()
        scipy.linalg.eig(a)
        t2 = time.perf_counter()
        np.linalg.eigvals(a)
        t3 = time.perf_counter()
        engine.process(int(stamps[i]), float(speeds[i]))
        t4 = time.perf_counter()
        eig_t[i] = t2 - t1
        eigvals_t[i] = t3 - t2
        engine_t[i] = t4 - t3
    print(f"engine start-up (Campbell {config.analysis.campbell_points} speeds + criticals): {startup * 1e3:.1f} ms")
    print(f"engine.process, {n} samples : {summary_us(engine_t)}")
    print(f"bare scipy.linalg.eig 48x48 : {summary_us(eig_t)}")
    print(f"bare numpy eigvals 48x48    : {summary_us(eigvals_t)}  (eigenvalues only: the floor of a sample)")
    print(f"ratio (median engine / median eig): {np.median(engine_t) / np.median(eig_t):.2f}")
    print(f"ratio (p99 engine / p99 eig)      : {np.percentile(engine_t, 99) / np.percentile(eig_t, 99):.2f}")
    print(f"ratio (median engine / median eigvals): {np.median(engine_t) / np.median(eigvals_t):.2f}")
    mean = float(np.mean(engine_t))
    print(f"mean engine {mean * 1e6:.1f} us per sample = {1 / mean:,.0f} samples/s on one core")
    return 0


if __name__ == "__main__":
    sys.exit(main())
