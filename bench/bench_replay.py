"""Replay throughput: speed samples per second from an MCAP bag through the engine to an output bag.

The bag is a realistic node session: 10,000 speed samples at 1 kHz (10 s) running up through the
1x critical, with the RotorState (and Alert, Campbell) messages the node records beside them.
Beside the replay, in the same run: the engine's own per-sample cost (the same samples fed straight
to a fresh MonitorEngine), the bare read+decode rate of the bag (the floor of any replay) and the
replay with the engine's answers cached (the replay's own cost: read, encode, write), split into a
fixed cost per replay and a cost per sample. Engines are built before timing (the start-up
Campbell diagram is not part of the per-sample cost). Aim (issue text): at least 2,000 samples/s
on one core.

    .venv/bin/python bench/bench_replay.py [--samples 10000] [--rate-hz 1000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from rotor_monitor.config import default_config_path, load_config
from rotor_monitor.engine.engine import MonitorEngine
from rotor_monitor.recording.reader import open_reader
from rotor_monitor.recording.replay import choose_speed_input, iter_raw_samples, replay
from rotor_monitor.recording.synthetic import record_synthetic_session
from rotor_monitor.ros.speed_input import SpeedDecoder


class _Cached:
    """Stands in for the engine: the answers of a real run, served in order (campbell etc. from it)."""

    def __init__(self, engine: MonitorEngine, results: list) -> None:
        self._engine = engine
        self._results = iter(results)

    def __getattr__(self, name: str) -> object:
        return getattr(self._engine, name)

    def process(self, stamp_ns: int, speed_rad_s: float) -> object:
        return next(self._results)


def _write_cost_us(work: Path, calls: int = 20000) -> float:
    """Median cost of one write() of a 1 kB message at full speed, background writer running."""
    from rotor_monitor.recording.session import SessionRecorder

    rec = SessionRecorder(work, config_text="", software_version="bench", name="write_cost")
    rec.add_topic("/x", "std_msgs/msg/Float64")
    data = bytes(1000)
    times = np.empty(calls)
    for i in range(calls):
        t0 = time.perf_counter()
        rec.write("/x", 1_000_000_000 + i, data)
        times[i] = time.perf_counter() - t0
    rec.close()
    return float(np.median(times) * 1e6)


def _eigvals_us(config: object, calls: int = 2000) -> float:
    """Median time of a bare numpy.linalg.eigvals of the default rotor's 48x48 state matrix (us)."""
    from rotor_monitor.physics.rotor import RotorModel

    a = RotorModel.from_config(config.rotor).state_matrix(150.0)  # type: ignore[attr-defined]
    times = np.empty(calls)
    for i in range(calls):
        t0 = time.perf_counter()
        np.linalg.eigvals(a)
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=10_000, help="speed samples in the bag")
    parser.add_argument("--rate-hz", type=float, default=1000.0, help="speed sample rate of the bag")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    config_path = default_config_path()
    config = load_config(config_path)
    work = Path(tempfile.mkdtemp(prefix="bench_replay_"))
    try:
        duration_s = (args.samples - 1) / args.rate_hz
        profile = ((0.0, 0.0), (0.8 * duration_s, 180.0), (duration_s, 180.0))  # a run-up through 1x critical
        bag = record_synthetic_session(
            work, config_path=config_path, profile=profile, rate_hz=args.rate_hz, name="bench"
        )

        # Floor: read and decode the speed samples only.
        reader = open_reader(bag)
        speed = choose_speed_input(bag, reader, topic=None, unit=None, joint_name=None)
        decoder = SpeedDecoder(speed.msgtype, speed.unit, speed.joint_name)
        read_rates = []
        samples: list[tuple[int, float]] = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            samples = []
            for raw in iter_raw_samples(bag, reader, speed):
                s = decoder.decode(raw.data)
                samples.append((s.stamp_ns or raw.publish_time_ns, s.speed_rad_s))
            read_rates.append(len(samples) / (time.perf_counter() - t0))
        reader.close()

        engine_us, replay_rates, replay_us, overhead_us = [], [], [], []
        for i in range(args.repeat):
            engine = MonitorEngine(config)
            results = []
            t0 = time.perf_counter()
            for stamp, value in samples:
                results.append(engine.process(stamp, value))
            engine_us.append((time.perf_counter() - t0) / len(samples) * 1e6)

            # The replay's own cost: the same run with the engine's answers served from memory.
            cached = _Cached(MonitorEngine(config), results)
            t0 = time.perf_counter()
            summary = replay(bag, output=work / f"cached{i}", engine_factory=lambda _cfg, e=cached: e, progress=False)
            overhead_us.append((time.perf_counter() - t0) / summary.samples * 1e6)

            prebuilt = MonitorEngine(config)
            out = work / f"out{i}"
            t0 = time.perf_counter()
            summary = replay(bag, output=out, engine_factory=lambda _cfg, e=prebuilt: e, progress=False)
            elapsed = time.perf_counter() - t0
            replay_rates.append(summary.samples / elapsed)
            replay_us.append(elapsed / summary.samples * 1e6)

        # Fixed cost of a replay (open, config, engine-free set-up, close): a 20-sample bag, cached answers.
        tiny = record_synthetic_session(work, config_path=config_path, profile=((0.0, 0.0), (0.19, 10.0)), name="tiny")
        fixed_s = []
        for i in range(args.repeat):
            engine = MonitorEngine(config)
            tiny_results = [
                engine.process(1_765_670_400_000_000_000 + k * 10_000_000, 10.0 * k / 19) for k in range(20)
            ]
            cached = _Cached(MonitorEngine(config), tiny_results)
            t0 = time.perf_counter()
            replay(tiny, output=work / f"tiny{i}", engine_factory=lambda _cfg, e=cached: e, progress=False)
            fixed_s.append(time.perf_counter() - t0)

        n = len(samples)
        med_replay = float(np.median(replay_rates))
        med_engine = float(np.median(engine_us))
        print(
            f"bag: {n} speed samples (std_msgs/Float64, {args.rate_hz:g} Hz run-up through the 1x critical, "
            f"{duration_s:.1f} s) + the node's RotorState/Alert/Campbell, MCAP zstd"
        )
        print(f"replay to output bag  : {med_replay:8.0f} samples/s  ({np.median(replay_us):7.1f} us/sample)")
        print(f"engine alone          : {1e6 / med_engine:8.0f} samples/s  ({med_engine:7.1f} us/sample)")
        floor_us = _eigvals_us(config)
        print(
            f"bare numpy eigvals 48x48 (the floor of any sample, measured now): {floor_us:.1f} us median;"
            f" engine / eigvals = {med_engine / floor_us:.2f}"
        )
        print(f"read + decode only    : {np.median(read_rates):8.0f} samples/s")
        print(
            f"replay without engine : {1e6 / np.median(overhead_us):8.0f} samples/s  "
            f"({np.median(overhead_us):7.1f} us/sample: read, decode, CDR-encode, write; engine answers cached)"
        )
        marginal = np.median(overhead_us) - np.median(fixed_s) / n * 1e6
        print(f"  of which fixed per replay: {np.median(fixed_s) * 1e3:.0f} ms; per sample: {marginal:.1f} us")
        print(f"ratio replay time / engine time: {np.median(replay_us) / med_engine:.2f}")
        paired = np.median(np.array(replay_us) - np.array(engine_us))
        print(f"replay - engine alone, paired per run: {paired:.1f} us/sample (all the replay adds, fixed cost too)")
        print(f"SessionRecorder.write() call (the node's hot path): {_write_cost_us(work):.2f} us median per call")
        verdict = "meets" if med_replay >= 2000 else "below"
        print(f"aim 2,000 samples/s: {verdict} (medians of {args.repeat} runs, one core)")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
