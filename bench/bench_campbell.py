"""A 1000-speed Campbell diagram of the default rotor against 1000 bare eigen-solutions.

Times ``campbell(model.solve, 1000 speeds, orders 1..10)`` (tracking by MAC, critical speeds and
stability root-found on the model) and, interleaved in the same run, 1000 bare
``scipy.linalg.eig`` calls of the same 48 x 48 state matrices (built beforehand, untimed) and
1000 ``model.solve`` calls (the model's own cost per point). Prints medians and the ratios, the
Campbell's own cost on a pre-solved grid, and the per-call time of ``assign_branches`` /
``branch_ids`` (the live monitor's per-sample labelling).

    .venv/bin/python bench/bench_campbell.py [--points 1000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.physics.campbell import assign_branches, branch_ids, campbell
from rotor_monitor.physics.rotor import RotorModel


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1000, help="grid speeds (default 1000)")
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions of each (default 5)")
    args = parser.parse_args(argv)

    cfg = load_config(default_config_path())
    model = RotorModel.from_config(cfg.rotor)
    low, high = cfg.analysis.speed_range_rad_s
    speeds = np.linspace(low, high, args.points)
    orders = cfg.analysis.critical_speed_orders
    matrices = [model.state_matrix(s) for s in speeds]

    calls = [0]

    def solve(speed: float):
        calls[0] += 1
        return model.solve(speed)

    result = campbell(solve, speeds, orders, state_matrix=model.state_matrix)  # warm-up
    clock = time.perf_counter
    t_campbell, t_eig, t_solve = [], [], []
    for _ in range(args.repeat):
        calls[0] = 0
        t0 = clock()
        result = campbell(solve, speeds, orders, state_matrix=model.state_matrix)
        t1 = clock()
        for a in matrices:
            scipy.linalg.eig(a)
        t2 = clock()
        for s in speeds:
            model.solve(s)
        t3 = clock()
        t_campbell.append(t1 - t0)
        t_eig.append(t2 - t1)
        t_solve.append(t3 - t2)

    samples = [model.solve(s) for s in np.linspace(low + 1.3, high - 1.3, 50)]
    t_assign = []
    for _ in range(20):
        t0 = clock()
        for s in samples:
            assign_branches(result, s)
        t_assign.append((clock() - t0) / len(samples))

    t_ids = []
    for _ in range(20):
        t0 = clock()
        for s in samples:
            branch_ids(result, s)
        t_ids.append((clock() - t0) / len(samples))

    # The Campbell's own cost beyond the model: the same run on grid solutions computed beforehand
    # (trial speeds of the root-finding still go to the model).
    pre = {float(s): model.solve(s) for s in speeds}

    def presolved(speed: float):
        hit = pre.get(speed)
        return hit if hit is not None else model.solve(speed)

    t_own = []
    for _ in range(args.repeat):
        t0 = clock()
        campbell(presolved, speeds, orders, state_matrix=model.state_matrix)
        t_own.append(clock() - t0)

    c, e, s = (float(np.median(t)) for t in (t_campbell, t_eig, t_solve))
    print(
        f"default rotor, {args.points} speeds {low:g}-{high:g} rad/s, orders {orders[0]:g}..{orders[-1]:g}, "
        f"{args.repeat} repetitions interleaved"
    )
    print(
        f"  campbell: {len(result.branches)} branches, {len(result.critical_speeds)} critical speeds, "
        f"{calls[0]} model solves ({calls[0] - args.points} beyond the grid: refinement and root-finding)"
    )
    print(f"{'':52s} {'median s':>10s}")
    print(f"{'campbell (tracking + criticals + stability)':52s} {c:10.4f}")
    print(f"{f'{args.points} x scipy.linalg.eig 48x48 (baseline)':52s} {e:10.4f}")
    print(f"{f'{args.points} x model.solve (the model itself)':52s} {s:10.4f}")
    print(f"ratio campbell / bare eig (medians): {c / e:.2f}")
    print(f"ratio campbell / model.solve loop (medians): {c / s:.2f}")
    print(
        f"campbell on a pre-solved grid (its own cost): median {np.median(t_own):.4f} s "
        f"= {np.median(t_own) / args.points * 1e6:.0f} us per speed"
    )
    print(f"assign_branches per call: median {np.median(t_assign) * 1e6:.1f} us")
    print(f"branch_ids per call (labels only): median {np.median(t_ids) * 1e6:.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
