"""One speed point of the default rotor against a bare eigen-solution of the same matrix.

Times ``RotorModel.solve(speed)`` (bearing equilibrium and coefficients, state matrix, eigenvalues
with eigenvectors, normalisation and classification) and, interleaved in the same run, a bare
``numpy.linalg.eig`` of the same 48 x 48 state matrix. Prints median and p99 of both and the ratio
of the medians (the figure that matters on a shared, noisy machine).

    .venv/bin/python bench/bench_point.py [--speed 100] [--repeat 2000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.physics.rotor import RotorModel


def _stats(samples: list[float]) -> tuple[float, float]:
    a = np.array(samples) * 1e3
    return float(np.median(a)), float(np.percentile(a, 99))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=100.0, help="spin speed, rad/s (default 100)")
    parser.add_argument("--repeat", type=int, default=2000, help="timed repetitions of each (default 2000)")
    args = parser.parse_args(argv)

    cfg = load_config(default_config_path())
    model = RotorModel.from_config(cfg.rotor)
    speed = args.speed
    a = model.state_matrix(speed)
    n = a.shape[0]
    for _ in range(50):  # warm-up
        model.solve(speed)
        np.linalg.eig(a)

    clock = time.perf_counter
    point, bare, bare_scipy, coeffs, state = [], [], [], [], []
    for _ in range(args.repeat):
        t0 = clock()
        model.solve(speed)
        t1 = clock()
        np.linalg.eig(a)
        t2 = clock()
        scipy.linalg.eig(a, check_finite=False)
        t3 = clock()
        c = model.bearing_coefficients(speed)
        t4 = clock()
        model.state_matrix(speed, c)
        t5 = clock()
        point.append(t1 - t0)
        bare.append(t2 - t1)
        bare_scipy.append(t3 - t2)
        coeffs.append(t4 - t3)
        state.append(t5 - t4)

    rows = [
        ("solve(speed): one full point", point),
        (f"numpy.linalg.eig {n}x{n} (baseline)", bare),
        (f"scipy.linalg.eig {n}x{n}, check_finite=False", bare_scipy),
        ("  of which bearing coefficients", coeffs),
        ("  of which state matrix", state),
    ]
    print(f"default rotor at {speed:g} rad/s, {args.repeat} repetitions, interleaved")
    print(f"{'':48s} {'median ms':>10s} {'p99 ms':>10s}")
    for label, samples in rows:
        med, p99 = _stats(samples)
        print(f"{label:48s} {med:10.4f} {p99:10.4f}")
    ratio = _stats(point)[0] / _stats(bare)[0]
    print(f"ratio point / bare eig (medians): {ratio:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
