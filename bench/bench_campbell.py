"""A 1000-speed Campbell diagram of the default rotor against 1000 bare eigen-solutions.

Times ``campbell(model.solve, 1000 speeds, orders 1..10, solve_many=model.iter_solve)`` (grid
eigen-solved in stacks by worker threads, tracking by MAC, critical speeds and stability
root-found on the model), the same with one thread (serial) and with the grid solved speed by
speed (as before the batch path) and, interleaved in the same run, 1000 bare
``scipy.linalg.eig`` calls of the same 48 x 48 state matrices (built beforehand, untimed),
1000 ``model.solve`` calls (the model's own cost per point) and ``model.solve_many`` over the
grid (2 threads and 1). Prints medians (and minima) and the ratios, the
Campbell's own cost on a pre-solved grid, and the per-call time of ``assign_branches`` /
``branch_ids`` (the live monitor's per-sample labelling).

    .venv/bin/python bench/bench_campbell.py [--points 1000] [--repeat 5] [--threads 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.physics.campbell import assign_branches, branch_ids, campbell
from rotor_monitor.physics.rotor import DEFAULT_THREADS, RotorModel


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1000, help="grid speeds (default 1000)")
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions of each (default 5)")
    parser.add_argument("--threads", type=int, default=DEFAULT_THREADS, help="iter_solve worker threads")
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

    def batch(threads: int):
        def many(grid: np.ndarray):
            calls[0] += grid.size
            return model.iter_solve(grid, threads=threads)

        return many

    def run(threads: int):  # threads 0: the grid by single solves, as before the batch path
        many = batch(threads) if threads else None
        return campbell(solve, speeds, orders, state_matrix=model.state_matrix, solve_many=many)

    result = run(args.threads)  # warm-up
    run(1)
    run(0)
    clock = time.perf_counter
    names = ("campbell", "serial", "single", "eig", "solve", "many", "many1")
    times: dict[str, list[float]] = {k: [] for k in names}
    for _ in range(args.repeat):
        calls[0] = 0
        t0 = clock()
        result = run(args.threads)
        t1 = clock()
        solves = calls[0]
        run(1)
        t2 = clock()
        run(0)
        t3 = clock()
        for a in matrices:
            scipy.linalg.eig(a)
        t4 = clock()
        for s in speeds:
            model.solve(s)
        t5 = clock()
        model.solve_many(speeds, threads=args.threads)
        t6 = clock()
        model.solve_many(speeds, threads=1)
        t7 = clock()
        for k, dt in zip(names, np.diff([t0, t1, t2, t3, t4, t5, t6, t7])):
            times[k].append(float(dt))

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

    med = {k: float(np.median(v)) for k, v in times.items()}
    c, e, m = med["campbell"], med["eig"], med["solve"]
    print(
        f"default rotor, {args.points} speeds {low:g}-{high:g} rad/s, orders {orders[0]:g}..{orders[-1]:g}, "
        f"{args.repeat} repetitions interleaved, {args.threads} threads"
    )
    print(
        f"  campbell: {len(result.branches)} branches, {len(result.critical_speeds)} critical speeds, "
        f"{solves} model solves ({solves - args.points} beyond the grid: refinement and root-finding)"
    )
    rows = (
        ("campbell", f"campbell, grid by model.iter_solve ({args.threads} threads)"),
        ("serial", "campbell, grid by model.iter_solve (1 thread, serial)"),
        ("single", "campbell, grid by model.solve per speed (before)"),
        ("eig", f"{args.points} x scipy.linalg.eig 48x48 (baseline)"),
        ("solve", f"{args.points} x model.solve (the model itself)"),
        ("many", f"model.solve_many, {args.points} speeds ({args.threads} threads)"),
        ("many1", f"model.solve_many, {args.points} speeds (1 thread)"),
    )
    print(f"{'':56s} {'median s':>10s} {'min s':>8s}")
    for key, label in rows:
        print(f"{label:56s} {med[key]:10.4f} {min(times[key]):8.4f}")
    same = [x.as_dict() for x in result.critical_speeds] == [x.as_dict() for x in run(0).critical_speeds]
    print(f"  critical speeds identical to the single-solve path: {'yes' if same else 'NO'}")
    print(f"ratio campbell / bare eig (medians): {c / e:.2f}")
    print(f"ratio campbell / model.solve loop (medians): {c / m:.2f}")
    print(f"ratio campbell serial / model.solve loop (medians): {med['serial'] / m:.2f}")
    print(f"speed-up campbell {args.threads} threads vs single solves (medians): {med['single'] / c:.2f}")
    print(
        f"campbell on a pre-solved grid (its own cost): median {np.median(t_own):.4f} s "
        f"= {np.median(t_own) / args.points * 1e6:.0f} us per speed"
    )
    print(f"assign_branches per call: median {np.median(t_assign) * 1e6:.1f} us")
    print(f"branch_ids per call (labels only): median {np.median(t_ids) * 1e6:.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
