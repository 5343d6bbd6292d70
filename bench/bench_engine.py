"""Per-sample cost of the monitor engine on the default rotor, against bare 48x48 eigvals in the same run.

Run: bench/run engine   (or .venv/bin/python bench/bench_engine.py [--only a,b] [--scale 0.5])

Scenarios (issue 15, "Speed"), each fed to a fresh engine at 1 kHz stamps, 0.3 rad/s normal noise on
the raw speed:
  (a) 20 rad/s^2 run-up through the 1x critical (~155.5 rad/s on the default rotor): 120 -> 190 rad/s
  (b) steady 200 rad/s for 5 s
  (c) 100 rad/s^2 run-up 60 -> 300 rad/s
  (d) 2 rad/s^2 run-up through the 1x critical: 150 -> 160 rad/s
Every sample is timed, in thread CPU time (time.thread_time: what the engine costs one core, not
what the host's other load stole from it; the wall time is printed beside it) and none is left out:
the amortized cost is the mean over all samples, including the few that do expensive work (a full
solve, a new interpolation window); the max and the share of time in samples above 5 bare eigvals
say how lumpy it is. Baseline: bare ``np.linalg.eigvals`` of the state matrix at the current
sample's speed, one solve after every ``--eig-every`` samples of the same loop, so the host's state
shifts both alike. Ratio = mean engine CPU / median eigvals CPU (the amortized cost in bare
eigensolves); targets (issue 15): <= 0.5 for (a), <= 0.1 for (b); (c) and (d) printed. The timers'
own cost (time.thread_time is a system call, about 1 us, and part of every interval measured) is
measured in the same loop as an empty interval and taken off every engine and eigvals figure; the
ratio with it left in is printed beside.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from rotor_monitor.config import Config, default_config_path, load_config
from rotor_monitor.engine.engine import MonitorEngine

RATE_HZ = 1000.0
NOISE_RAD_S = 0.3
SPIKE_EIGVALS = 5.0  # a sample above this many bare eigvals counts as a spike


@dataclass(frozen=True)
class Scenario:
    """A speed profile: linear from ``start`` to ``end`` rad/s over ``seconds`` (steady when equal)."""

    key: str
    title: str
    start_rad_s: float
    end_rad_s: float
    seconds: float
    target: float | None  # issue 15's bound on mean engine / median eigvals; None: printed only

    def speeds(self, scale: float, seed: int) -> np.ndarray:
        """Raw speeds (rad/s), one per ms: the noiseless profile plus normal noise (seeded)."""
        seconds = self.seconds * scale
        n = math.floor(seconds * RATE_HZ) + 1
        end = self.start_rad_s + (self.end_rad_s - self.start_rad_s) * scale
        clean = np.linspace(self.start_rad_s, end, n)
        return clean + np.random.default_rng(seed).normal(0.0, NOISE_RAD_S, n)


SCENARIOS = (
    Scenario("a", "20 rad/s^2 run-up 120 -> 190 rad/s, through the 1x critical", 120.0, 190.0, 3.5, 0.5),
    Scenario("b", "steady 200 rad/s for 5 s", 200.0, 200.0, 5.0, 0.1),
    Scenario("c", "100 rad/s^2 run-up 60 -> 300 rad/s", 60.0, 300.0, 2.4, None),
    Scenario("d", "2 rad/s^2 run-up 150 -> 160 rad/s, through the 1x critical", 150.0, 160.0, 5.0, None),
)


@dataclass(frozen=True)
class Result:
    scenario: Scenario
    samples: int
    startup_s: float
    engine_cpu_s: np.ndarray  # thread CPU time of each process() call
    engine_wall_s: np.ndarray  # wall time of each process() call
    eig_cpu_s: np.ndarray  # thread CPU time of each interleaved bare eigvals
    eig_wall_s: np.ndarray
    rejected: int
    size: int = 48  # the state matrix's order
    #: the timers' own cost inside every interval (an empty one between the same clock reads, one per
    #: block of the same loop): thread_time is a system call (about 1 us), in each sample's figure too
    timer_cpu_s: np.ndarray = field(default_factory=lambda: np.zeros(1))

    @property
    def timer_s(self) -> float:
        """Median CPU time of an empty interval (s), subtracted from every engine and eigvals figure."""
        return float(np.median(self.timer_cpu_s))

    @property
    def mean_s(self) -> float:
        """Amortized CPU time per sample (s): every sample counted, the timers' own cost taken off."""
        return float(np.mean(self.engine_cpu_s)) - self.timer_s

    @property
    def eig_median_s(self) -> float:
        return float(np.median(self.eig_cpu_s)) - self.timer_s

    @property
    def raw_ratio(self) -> float:
        """The ratio with the timers' cost left in both figures."""
        return float(np.mean(self.engine_cpu_s) / np.median(self.eig_cpu_s))

    @property
    def ratio(self) -> float:
        return self.mean_s / self.eig_median_s

    def fifths(self) -> list[float]:
        """The ratio over each fifth of the run (does it drift with the host or along the profile?)."""
        engine, eig = np.array_split(self.engine_cpu_s, 5), np.array_split(self.eig_cpu_s, 5)
        timer = self.timer_s
        return [float((np.mean(e) - timer) / (np.median(b) - timer)) for e, b in zip(engine, eig)]


def run(config: Config, scenario: Scenario, scale: float, eig_every: int, seed: int) -> Result:
    """Feed the scenario to a fresh engine; time each sample and one bare eigvals per ``eig_every``."""
    speeds = scenario.speeds(scale, seed).tolist()
    n = len(speeds)
    t0 = time.perf_counter()
    engine = MonitorEngine(config)
    startup = time.perf_counter() - t0
    model = engine.model
    engine_cpu, engine_wall = np.empty(n), np.empty(n)
    m = -(-n // eig_every)
    eig_cpu, eig_wall, timer_cpu = np.empty(m), np.empty(m), np.empty(m)
    wall, cpu, eigvals = time.perf_counter, time.thread_time, np.linalg.eigvals
    rejected = 0
    for k, start in enumerate(range(0, n, eig_every)):
        for i in range(start, min(start + eig_every, n)):
            speed = speeds[i]
            c1, t1 = cpu(), wall()
            state = engine.process(1_000_000_000 + i * 1_000_000, speed)
            t2, c2 = wall(), cpu()
            engine_cpu[i], engine_wall[i] = c2 - c1, t2 - t1
            rejected += not hasattr(state, "nearest_modes")
        a = model.state_matrix(max(speeds[i], engine.min_model_speed_rad_s))  # untimed, as the engine builds it
        c1, t1 = cpu(), wall()
        eigvals(a)
        t2, c2 = wall(), cpu()
        eig_cpu[k], eig_wall[k] = c2 - c1, t2 - t1
        c1, t1 = cpu(), wall()  # nothing: the timers' own cost
        t2, c2 = wall(), cpu()
        timer_cpu[k] = c2 - c1
    return Result(
        scenario, n, startup, engine_cpu, engine_wall, eig_cpu, eig_wall, rejected, 2 * model.n_dof, timer_cpu
    )


#: Issue 17: with clearance cases, a sample of the 20 rad/s^2 run-up at most 1.5 bare eigvals of one
#: case's state matrix, amortized (the other scenarios printed).
CASES_TARGET = 1.5
CASES = False  # set by --config: a config with more than one governing case


def verdict(r: Result) -> str:
    target = r.scenario.target
    if CASES:
        target = CASES_TARGET if r.scenario.key == "a" else None
    return "printed" if target is None else f"target <= {target:g}: {'PASS' if r.ratio <= target else 'MISS'}"


def report(r: Result, criticals: str) -> None:
    s, us = r.scenario, 1e6
    e, w, eig = r.engine_cpu_s - r.timer_s, r.engine_wall_s, r.eig_cpu_s - r.timer_s  # CPU: timers' cost off
    worst = int(np.argmax(e))
    spikes = e > SPIKE_EIGVALS * r.eig_median_s
    print(f"({s.key}) {s.title}: {r.samples} samples at 1 kHz, noise {NOISE_RAD_S:g} rad/s, fresh engine ({criticals})")
    print(
        f"    engine.process CPU  mean {r.mean_s * us:7.1f} us (amortized: every sample)   median "
        f"{np.median(e) * us:7.1f} us   p99 {np.percentile(e, 99) * us:7.1f} us   max {e[worst] * us:7.1f} us "
        f"(sample {worst})   = {1 / r.mean_s:,.0f} samples/s on one core"
    )
    print(
        f"    engine.process wall mean {np.mean(w) * us:7.1f} us   median {np.median(w) * us:7.1f} us   p99 "
        f"{np.percentile(w, 99) * us:7.1f} us   max {w.max() * us:7.1f} us (wall - CPU: the host's other load)"
    )
    print(
        f"    expensive samples (CPU > {SPIKE_EIGVALS:g} bare eigvals): {int(spikes.sum())}, "
        f"{e[spikes].sum() / e.sum() * 100:.1f} % of the engine's CPU time"
        + (f"; rejected samples {r.rejected}" if r.rejected else "")
    )
    print(
        f"    bare np.linalg.eigvals {r.size}x{r.size} (one case) at these speeds, {len(eig)} interleaved: CPU median "
        f"{r.eig_median_s * us:7.1f} us   p99 {np.percentile(eig, 99) * us:7.1f} us; wall median "
        f"{np.median(r.eig_wall_s) * us:7.1f} us"
    )
    print(
        f"    timers' own cost in each interval (an empty one, median of {len(r.timer_cpu_s)}): "
        f"{r.timer_s * us:.2f} us CPU, taken off every engine and eigvals figure above and below"
    )
    print(
        f"    ratio mean engine CPU / median eigvals CPU = {r.ratio:.3f} ({verdict(r)}); with the timers' cost "
        f"left in {r.raw_ratio:.3f}; median/median {np.median(e) / r.eig_median_s:.3f}; wall "
        f"mean/mean {np.mean(w) / np.mean(r.eig_wall_s):.3f}; per fifth of the run "
        f"{' '.join(f'{x:.2f}' for x in r.fifths())}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="abcd", help="scenarios to run, e.g. 'ab' (default abcd)")
    parser.add_argument("--scale", type=float, default=1.0, help="length of every scenario (1: as listed)")
    parser.add_argument("--eig-every", type=int, default=10, help="one bare eigvals after this many samples")
    parser.add_argument("--seed", type=int, default=15)
    parser.add_argument(
        "--config",
        default=None,
        help="rotor config (default: the packaged default rotor); with several governing clearance cases "
        "(config/multistage_pump.yaml) the target is issue 17's: (a) <= 1.5 bare eigvals of one case",
    )
    args = parser.parse_args(argv)
    config = load_config(args.config or default_config_path())
    global CASES  # noqa: PLW0603 - one switch of the printed targets
    CASES = len(config.governing_cases) > 1
    if CASES:
        print(f"{config.rotor.name}: governing cases {', '.join(config.governing_cases)}, all at every sample")
    t0 = time.perf_counter()
    probe = MonitorEngine(config)
    first_startup = time.perf_counter() - t0
    criticals = "1x criticals " + ", ".join(f"{w.critical.speed_rad_s:.1f}" for w in probe.watched_criticals) + " rad/s"
    del probe
    results = [
        run(config, s, args.scale, args.eig_every, args.seed) for s in SCENARIOS if s.key in args.only.replace(",", "")
    ]
    print(f"engine start-up (Campbell {config.analysis.campbell_points} speeds, criticals, onset):")
    startups = [r.startup_s for r in results]
    print(
        f"    first in this process {first_startup * 1e3:.1f} ms; fresh engines of the scenarios: median "
        f"{np.median(startups) * 1e3:.1f} ms, max {max(startups) * 1e3:.1f} ms"
    )
    for r in results:
        report(r, criticals)
    print("summary: amortized engine.process per sample in bare eigvals (mean engine CPU / median eigvals CPU)")
    for r in results:
        print(
            f"    ({r.scenario.key}) {r.ratio:6.3f}  {verdict(r):20s}  mean {r.mean_s * 1e6:7.1f} us, max "
            f"{r.engine_cpu_s.max() * 1e3:6.2f} ms, eigvals {r.eig_median_s * 1e6:6.1f} us, "
            f"{1 / r.mean_s:,.0f} samples/s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
