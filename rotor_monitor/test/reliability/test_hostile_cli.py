"""Hostile command lines (issue 14): one clear error line, never a traceback, a hang or silent nonsense.

Each hand-written case runs the real ``rotor-monitor`` in a process of its own with its working
directory inside tmp_path: a file that is not a bag, a FIFO or a device given as a bag; configs
whose physics overflows (bearings must refuse them as campbell does, and so must replay, run and
demo before they start anything); ``-o`` naming a non-.png file for a PNG, a directory, a device,
a FIFO or a symlink; grids beyond the config's caps; control characters in the rotor name; a
Campbell verdict that must agree with the grid. The fuzz sweep puts values at the float limits
into every numeric key of the default config and runs bearings, campbell and replay in-process.
"""

from __future__ import annotations

import contextlib
import copy
import io
import itertools
import json
import math
import numbers
import os
import pty
import random
import re
import stat
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import yaml

from rotor_monitor.cli import main as cli_main
from rotor_monitor.config import default_config_path, safe_load
from rotor_monitor.physics.campbell import StabilityCrossing
from rotor_monitor.physics.types import Whirl
from test.processes import run_together

pytestmark = pytest.mark.timeout(300)

REPO = Path(__file__).resolve().parents[3]  # the repository (bags/)
SAMPLE_BAG = REPO / "bags" / "sample_runup"
DEFAULT_TEXT = default_config_path().read_text()
DEFAULT_TREE = safe_load(DEFAULT_TEXT)
# bench/bench_reliability.py runs more examples: ROTOR_MONITOR_FUZZ_SCALE=4 (default 1).
FUZZ_SCALE = float(os.environ.get("ROTOR_MONITOR_FUZZ_SCALE", "1"))
TRIED: dict[str, int] = {}
CLI = [sys.executable, "-c", "import sys; from rotor_monitor.cli import main; sys.exit(main())"]


def scaled(examples: int) -> int:
    return max(1, int(examples * FUZZ_SCALE))


def rotor_monitor(*args: str, cwd: Path, timeout: float = 120.0, **kwargs) -> subprocess.CompletedProcess:
    """The real command line in a process of its own (stdin closed: nothing may wait for input)."""
    return subprocess.run(
        [*CLI, *args],
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        **kwargs,
    )


def rotor_monitor_each(
    commands: list[list[str]], cwd: Path, timeout: float = 120.0
) -> list[subprocess.CompletedProcess]:
    """``rotor_monitor(*command)`` for independent commands, two processes at a time (CI time: this host
    has two cores); the completed processes in order. Each is the real command line in a process of
    its own as above; none may wait for another (each has its own timeout)."""
    return run_together([[*CLI, *command] for command in commands], timeout=timeout, at_a_time=2, cwd=cwd,
                        stdin=subprocess.DEVNULL)  # fmt: skip


#: What `replay` says before it re-runs itself with a recording's numerics (cli/replay.py), on a CPU
#: whose OpenBLAS kernel or numpy SIMD targets differ from the recording's: information, not an error.
RERUN_NOTE = "rotor-monitor replay: running with the recording's "


def without_warnings(err: str) -> list[str]:
    """stderr's lines but the plausibility warnings (rotor_monitor/plausibility.py), which may come
    before the error: each names a key, its value and the range it is far outside of; and but the note
    of a replay re-run with the recording's numerics (RERUN_NOTE), which depends on the CPU."""
    lines = err.strip().splitlines()
    for line in lines:
        if ": warning: " in line:
            assert " = " in line and "far outside" in line, line
    return [line for line in lines if ": warning: " not in line and not line.startswith(RERUN_NOTE)]


def refused(proc: subprocess.CompletedProcess, command: str, *fragments: str) -> str:
    """Exit 2, stderr one line ``rotor-monitor <command>: error: ...`` holding every fragment (after
    any plausibility warnings)."""
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = without_warnings(proc.stderr)
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"rotor-monitor {command}: error: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def argparse_refused(proc: subprocess.CompletedProcess, command: str, *fragments: str) -> str:
    """An argparse error: exit 2, its usage lines, then one error line holding every fragment."""
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"rotor-monitor {command}: error: "), proc.stderr
    for fragment in fragments:
        assert fragment in last, (fragment, last)
    return last


def config_with(tmp_path: Path, old: str, new: str, name: str = "hostile.yaml") -> Path:
    assert old in DEFAULT_TEXT, old
    path = tmp_path / name
    path.write_text(DEFAULT_TEXT.replace(old, new, 1))
    return path


@pytest.fixture()
def work(tmp_path: Path) -> Path:
    """A working directory inside tmp_path holding sentinel files that must survive every case."""
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    for name in ("keep.txt", "bearings.png", "campbell.png"):
        (cwd / name).write_text(f"sentinel {name}\n")
    return cwd


def sentinels_intact(cwd: Path) -> None:
    for name in ("keep.txt", "bearings.png", "campbell.png"):
        assert (cwd / name).read_text() == f"sentinel {name}\n", name


# --------------------------------------------------------------------------- not a bag (item 3)


@pytest.mark.parametrize("command", [["bag", "info"], ["replay"], ["report"]])
def test_a_regular_file_is_not_a_bag(work: Path, command: list[str]) -> None:
    (work / "f").write_text("hi\n")
    proc = rotor_monitor(*command, "f", cwd=work)
    refused(proc, " ".join(command), "f is not a bag", "metadata.yaml")  # as typed: "bag info"
    sentinels_intact(work)
    assert sorted(p.name for p in work.iterdir()) == ["bearings.png", "campbell.png", "f", "keep.txt"]


def test_directories_a_fifo_and_a_device_are_not_bags(work: Path) -> None:
    (work / "empty").mkdir()
    (work / "nometa").mkdir()
    (work / "nometa" / "x.db3").write_bytes(b"\0" * 16)
    os.mkfifo(work / "fifo")  # opening it would block forever: must not be opened
    cases = (
        (("bag", "info", "empty"), "bag info", "has no metadata.yaml"),
        (("bag", "info", "nometa"), "bag info", "has no metadata.yaml"),
        (("bag", "info", "fifo"), "bag info", "fifo is not a bag"),
        (("bag", "info", "/dev/null"), "bag info", "/dev/null is not a bag"),
        (("replay", "fifo"), "replay", "fifo is not a bag"),
    )
    procs = rotor_monitor_each([list(command) for command, _, _ in cases], cwd=work, timeout=60)
    for proc, (_, named, fragment) in zip(procs, cases):
        refused(proc, named, fragment)
    sentinels_intact(work)


def test_a_fifo_inside_a_bag_is_never_opened(work: Path) -> None:
    bag = work / "fifobag"
    bag.mkdir()
    (bag / "metadata.yaml").write_bytes((SAMPLE_BAG / "metadata.yaml").read_bytes())
    for mcap in SAMPLE_BAG.glob("*.mcap"):
        os.mkfifo(bag / mcap.name)  # a reader opening it would wait forever for a writer
    commands = [["bag", "info", "fifobag"], ["replay", "fifobag", "-o", "out"], ["report", "fifobag", "-o", "rep"]]
    for command, proc in zip(commands, rotor_monitor_each(commands, cwd=work, timeout=60)):
        refused(proc, " ".join(command[:2]) if command[0] == "bag" else command[0], "is not a regular file (a FIFO")
    assert not (work / "out").exists() and not (work / "rep").exists()
    sentinels_intact(work)


def test_a_fifo_as_metadata_yaml_is_never_opened_nor_replaced(work: Path) -> None:
    """replay hung reading it (bagmeta.read_metadata), bag repair replaced it with a file of its own."""
    bag = work / "fifometa"
    bag.mkdir()
    for mcap in SAMPLE_BAG.glob("*.mcap"):
        (bag / mcap.name).write_bytes(mcap.read_bytes())
    os.mkfifo(bag / "metadata.yaml")
    commands = [["bag", "info", "fifometa"], ["replay", "fifometa", "-o", "out"], ["report", "fifometa", "-o", "rep"]]
    for command, proc in zip(commands, rotor_monitor_each(commands, cwd=work, timeout=60)):
        named = " ".join(command[:2]) if command[0] == "bag" else command[0]  # "bag info" as typed
        refused(proc, named, "metadata.yaml is not a regular file")
    proc = rotor_monitor("bag", "repair", "fifometa", cwd=work, timeout=60)
    refused(proc, "bag repair", "refusing to repair fifometa: fifometa/metadata.yaml is not a regular file")
    assert stat.S_ISFIFO(os.lstat(bag / "metadata.yaml").st_mode)
    mcaps = [m.name for m in SAMPLE_BAG.glob("*.mcap")]
    assert sorted(p.name for p in bag.iterdir()) == sorted(["metadata.yaml", *mcaps])
    assert not (work / "out").exists() and not (work / "rep").exists()
    sentinels_intact(work)


# --------------------------------------------------------------------------- physics without a finite answer (4, 7)

ELEMENT = "length_m: 0.3, outer_diameter_m: 0.05, count: 5}"
OVERFLOWING = {
    "tiny_modulus": ("youngs_modulus_pa: 2.0e11", "youngs_modulus_pa: 1.0e-308", "static bearing loads = nan"),
    "huge_element": (ELEMENT, ELEMENT.replace("0.3", "1.0e308"), "cannot be solved"),
    "tiny_element": (ELEMENT, ELEMENT.replace("0.3", "1.0e-300"), "cannot be solved"),
    "huge_viscosity": ("viscosity_pa_s: 0.02", "viscosity_pa_s: 1.0e300", "no finite answer"),
    "huge_permeability": ("permeability_ratio: 1.0e-4", "permeability_ratio: 1.0e300", "no finite answer"),
}


@pytest.mark.parametrize("case", sorted(OVERFLOWING))
def test_bearings_refuses_what_the_physics_cannot_solve(work: Path, tmp_path: Path, case: str) -> None:
    old, new, fragment = OVERFLOWING[case]
    cfg = config_with(tmp_path, old, new)
    proc = rotor_monitor("bearings", str(cfg), cwd=work)
    refused(proc, "bearings", fragment)
    assert proc.stdout == ""
    if fragment == "no finite answer":  # the message says which bearing and which keys to check
        assert "rotor.bearings[0]" in proc.stderr and "viscosity_pa_s" in proc.stderr


@pytest.mark.parametrize("case", ["tiny_modulus", "huge_viscosity"])
def test_every_command_that_builds_the_model_refuses_it_alike(work: Path, tmp_path: Path, case: str) -> None:
    old, new, _ = OVERFLOWING[case]
    cfg = config_with(tmp_path, old, new)
    message = refused(rotor_monitor("bearings", str(cfg), cwd=work), "bearings").split(": error: ")[1]
    assert "no finite answer" in message or "static bearing loads = nan" in message, message
    # the same words in every command (finite_bearing_sweeps, RotorModel's static loads)
    again = refused(rotor_monitor("campbell", str(cfg), "--speeds", "10:300:5", cwd=work), "campbell")
    assert again.split(": error: ")[1] == message
    out = tmp_path / "replayed"
    proc = rotor_monitor("replay", str(SAMPLE_BAG), "--config", str(cfg), "-o", str(out), cwd=work)
    assert refused(proc, "replay").split(": error: ")[1] == message
    assert not out.exists()
    sentinels_intact(work)


def test_demo_refuses_the_config_before_starting_anything(work: Path, tmp_path: Path) -> None:
    cfg = config_with(tmp_path, "permeability_ratio: 1.0e-4", "permeability_ratio: 1.0e300")
    proc = rotor_monitor(
        "demo", "--config", str(cfg), "--quick", "--bags", "b", "--out", "o", "--no-namespace", cwd=work, timeout=120
    )
    refused(proc, "demo", "no finite answer")
    assert proc.stdout == ""  # no "starting the monitor node" line: nothing was started
    assert not (work / "b").exists() and not (work / "o").exists()


@pytest.mark.live
def test_run_refuses_the_config_in_one_line(work: Path, tmp_path: Path) -> None:
    cfg = config_with(tmp_path, "youngs_modulus_pa: 2.0e11", "youngs_modulus_pa: 1.0e-308")
    proc = rotor_monitor("run", "--ros-args", "-p", f"rotor_config:={cfg}", cwd=work, timeout=120)
    refused(proc, "run", "static bearing loads = nan")


# --------------------------------------------------------------------------- -o (item 5)


@pytest.mark.parametrize(("command", "name"), [("bearings", "x.txt"), ("bearings", "NAME"), ("campbell", "x.png.txt")])
def test_png_needs_a_png_name(work: Path, command: str, name: str) -> None:
    before = sorted(p.name for p in work.iterdir())
    proc = rotor_monitor(command, "--speeds", "10:300:3", "--format", "png", "-o", name, cwd=work)
    refused(proc, command, "use a file name ending in .png")
    assert sorted(p.name for p in work.iterdir()) == before
    sentinels_intact(work)


def test_png_says_exactly_what_it_wrote_and_replaces_a_regular_file(work: Path) -> None:
    (work / "old.png").write_text("old\n")
    proc = rotor_monitor("bearings", "--speeds", "10:300:3", "--format", "png", "-o", "old.png", cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "wrote old.png\n"
    assert (work / "old.png").read_bytes().startswith(b"\x89PNG")
    sentinels_intact(work)


def test_o_refuses_a_directory_a_device_a_fifo_and_a_symlink(work: Path, tmp_path: Path) -> None:
    (work / "folder.png").mkdir()
    (work / "folder.json").mkdir()
    os.mkfifo(work / "pipe.png")
    target = tmp_path / "outside.txt"
    target.write_text("outside\n")
    (work / "link.png").symlink_to(target)
    (work / "link.json").symlink_to(target)
    (work / "dangling.json").symlink_to(tmp_path / "created_through_link.json")
    cases = (
        (("--format", "png", "-o", "folder.png"), "it is a directory"),
        (("--format", "json", "-o", "folder.json"), "it is a directory"),
        (("--format", "png", "-o", "pipe.png"), "not a regular file"),
        (("--format", "json", "-o", "pipe.png"), "not a regular file"),
        (("--format", "png", "-o", "link.png"), "it is a symlink"),
        (("--format", "json", "-o", "link.json"), "it is a symlink"),
        (("--format", "csv", "-o", "dangling.json"), "it is a symlink"),
        (("--format", "png", "-o", "/dev/null"), "use a file name ending in .png"),
        (("--format", "json", "-o", "/dev/null"), "not a regular file"),
        (("--format", "png", "-o", str(tmp_path / "nodir" / "x.png")), "No such file or directory"),
    )
    procs = rotor_monitor_each([["bearings", "--speeds", "10:300:3", *args] for args, _ in cases], cwd=work, timeout=60)
    for proc, (_, fragment) in zip(procs, cases):
        refused(proc, "bearings", fragment)
    assert target.read_text() == "outside\n"
    assert not (tmp_path / "created_through_link.json").exists()
    assert list((work / "folder.png").iterdir()) == [] and list((work / "folder.json").iterdir()) == []
    assert not (tmp_path / "nodir").exists()
    kept = ["keep.txt", "bearings.png", "campbell.png", "folder.png", "folder.json", "pipe.png"]
    assert sorted(p.name for p in work.iterdir()) == sorted([*kept, "link.png", "link.json", "dangling.json"])
    sentinels_intact(work)


# --------------------------------------------------------------------------- grid limits and progress (item 11)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("--speeds", "10:300:200000"), "at most 20000 speeds"),
        (("--speeds", "1e6"), "<= 100000 rad/s"),
        (("--orders", "1e300"), "each <= 100"),
        (("--orders", ",".join(["1"] * 51)), "at most 50 orders"),
    ],
)
def test_campbell_grids_are_capped_as_the_config_caps_them(work: Path, args: tuple[str, ...], fragment: str) -> None:
    proc = rotor_monitor("campbell", *args, cwd=work, timeout=60)
    argparse_refused(proc, "campbell", fragment)
    assert proc.stdout == ""


def test_a_long_campbell_shows_progress_on_a_terminal_not_in_its_json(work: Path) -> None:
    master, slave = pty.openpty()
    try:
        proc = subprocess.Popen(
            [*CLI, "campbell", "--speeds", "10:300:1000", "--format", "json"],
            cwd=work,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=slave,
        )
        os.close(slave)
        slave = -1
        out, _ = proc.communicate(timeout=240)
        chunks = []
        with contextlib.suppress(OSError):  # EIO once the child's end is closed
            while chunk := os.read(master, 65536):
                chunks.append(chunk)
    finally:
        os.close(master)
        if slave >= 0:
            os.close(slave)
    assert proc.returncode == 0
    data = json.loads(out)  # stdout is pure JSON
    assert len(data["speeds_rad_s"]) == 1000
    terminal = b"".join(chunks).decode()
    assert "campbell: speeds solved: 1000/1000 (100%)" in terminal, terminal


# --------------------------------------------------------------------------- control characters (item 12)

EVIL_NAME = 'name: "pump\\nFAKE LINE\\e[2J\\0\\x7f\\x9b"'


def test_control_characters_of_the_rotor_name_are_escaped(work: Path, tmp_path: Path) -> None:
    cfg = config_with(tmp_path, "name: paper_pump_rotor_double_porous", EVIL_NAME)
    commands = [[command, str(cfg), "--speeds", "10:300:3"] for command in ("bearings", "campbell")]
    for proc in rotor_monitor_each(commands, cwd=work):
        assert proc.returncode == 0, proc.stderr
        assert not re.search("[\x00-\x08\x0b-\x1f\x7f-\x9f]", proc.stdout), proc.stdout[:300]
        first = proc.stdout.splitlines()[0]
        assert first.startswith("rotor pump\\nFAKE LINE\\x1b[2J\\x00\\x7f\\x9b: "), first
        assert "\nFAKE LINE" not in proc.stdout
    data = json.loads(rotor_monitor("campbell", str(cfg), "--speeds", "10:300:3", "--format", "json", cwd=work).stdout)
    assert data["rotor"] == "pump\nFAKE LINE\x1b[2J\x00\x7f\x9b"  # JSON carries the exact name, escaped by json


def test_control_characters_in_an_error_line_are_escaped(work: Path) -> None:
    name = "bag\nFAKE\x1b[31m"
    (work / name).write_text("hi\n")
    proc = rotor_monitor("bag", "info", name, cwd=work)
    line = refused(proc, "bag info", "bag\\nFAKE\\x1b[31m is not a bag")
    assert "\x1b" not in line


# --------------------------------------------------------------------------- verdict (item 8)


def _ranges_agree_with_grid(data: dict) -> None:
    speeds = data["speeds_rad_s"]
    zeta = data["lowest_damping"]["damping_ratio"]
    ranges = data["unstable_ranges_rad_s"]
    for lo, hi in ranges:
        assert hi is None or lo <= hi, ranges
    for a, b in itertools.pairwise(ranges):
        assert a[1] is not None and a[1] <= b[0], ranges
    for s, z in zip(speeds, zeta):
        if z is None:
            continue
        inside = any(lo <= s and (hi is None or s <= hi) for lo, hi in ranges)
        if z < -1e-9:
            assert inside, (s, z, ranges)
        elif z > 1e-9:
            assert not inside or any(s in (lo, hi) for lo, hi in ranges), (s, z, ranges)
    onset = data["instability_onset_rad_s"]
    assert onset == (ranges[0][0] if ranges else None)
    assert data["unstable_at_start"] == bool(ranges and ranges[0][0] == speeds[0] and (zeta[0] or 0) < -1e-9)


def test_a_micrometre_shaft_element_gets_a_verdict_that_agrees_with_the_grid(work: Path, tmp_path: Path) -> None:
    cfg = config_with(tmp_path, ELEMENT, ELEMENT + "\n      - {length_m: 1.0e-6, outer_diameter_m: 0.05}")
    grid = ["--speeds", "10:300:30", "--orders", "1"]
    proc = rotor_monitor("campbell", str(cfg), *grid, "--format", "json", cwd=work, timeout=240)
    assert proc.returncode == 0, proc.stderr
    _ranges_agree_with_grid(json.loads(proc.stdout))
    code, table, _ = in_process(["campbell", str(cfg), *grid])
    assert code == 0
    assert "becomes stable again" not in table  # a branch unstable from the start never "became" unstable
    assert ("stable over the whole range" in table) == ("UNSTABLE" not in table and "onset" not in table)


def _crossing(speed: float, destabilizing: bool) -> StabilityCrossing:
    return StabilityCrossing(speed, 0, destabilizing, 100.0, Whirl.FORWARD)


def test_unstable_ranges_count_a_branch_born_unstable_and_end_at_the_last_stabilizing_crossing() -> None:
    from rotor_monitor.physics.campbell import unstable_ranges

    speeds = np.array([10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    valid = np.arange(6)
    # stable, stable, born unstable (no crossing), unstable, stable (two branches settle), stable
    grid = np.array([False, False, True, True, False, False])
    crossings = [_crossing(41.0, False), _crossing(45.0, False)]
    assert unstable_ranges(speeds, valid, grid, crossings) == ((30.0, 45.0),)
    # unstable at the start, a stabilizing crossing right above it, unstable again to the top
    grid = np.array([True, False, False, True, True, True])
    crossings = [_crossing(10.0004, False), _crossing(37.5, True)]
    assert unstable_ranges(speeds, valid, grid, crossings) == ((10.0, 10.0004), (37.5, None))
    # a skipped speed in between: the edge is searched between the solved neighbours
    assert unstable_ranges(speeds, np.array([0, 2, 3]), np.array([False, False, True, True, True, True]), []) == (
        (30.0, None),
    )


# --------------------------------------------------------------------------- fuzz: float limits in every key

LIMITS = (1e-308, 5e-324, 1e308, 1.7976931348623157e308, -1e308, 0.0, -1e-300, -5e-324, 1e-300, 1e300)


def numeric_leaves(node: object, path: tuple = ()) -> Iterator[tuple]:
    if isinstance(node, dict):
        for key, value in node.items():
            yield from numeric_leaves(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from numeric_leaves(value, (*path, i))
    elif isinstance(node, numbers.Real) and not isinstance(node, bool):
        yield path


def with_value(path: tuple, value: float) -> str:
    tree = copy.deepcopy(DEFAULT_TREE)
    node = tree
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return yaml.safe_dump(tree, sort_keys=False)


LEAVES = sorted(numeric_leaves(DEFAULT_TREE), key=str)
COMBOS = [(path, value) for path in LEAVES for value in LIMITS]


def sample(count: int, seed: int) -> list[tuple[tuple, float]]:
    """A deterministic sample of key x value, every key at least once when count allows."""
    rng = random.Random(seed)
    picked = [(path, rng.choice(LIMITS)) for path in LEAVES]
    rng.shuffle(picked)
    rest = [c for c in COMBOS if c not in picked]
    if count <= len(picked):
        return picked[:count]
    return picked + rng.sample(rest, min(count - len(picked), len(rest)))


def in_process(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli_main(argv)  # anything raised here fails the test
    return code, out.getvalue(), err.getvalue()


def check_outcome(command: str, code: int, out: str, err: str, where: str) -> None:
    if code == 2:
        lines = without_warnings(err)
        assert len(lines) == 1 and lines[0].startswith(f"rotor-monitor {command}: error: "), (where, err)
        return
    assert code == 0, (where, code, err)
    assert "Traceback" not in err and not without_warnings(err), (where, err)
    assert not re.search(r"\bnan\b", out, re.IGNORECASE), (where, out[:2000])
    if command == "bearings":
        assert not re.search(r"\binf\b", out), (where, out[:2000])
    if command == "campbell":
        assert "becomes stable again" not in out
        lowest = re.search(r"lowest damping ratio (-?[0-9.]+)", out)
        if "stable over the whole range" in out and lowest:
            assert float(lowest.group(1)) > -1e-5, (where, out[-800:])


@pytest.mark.parametrize("command", ["bearings", "campbell"])
def test_float_limits_in_every_numeric_key(tmp_path: Path, command: str) -> None:
    cfg = tmp_path / "limits.yaml"
    for path, value in sample(scaled(2 * len(LEAVES) if command == "bearings" else len(LEAVES)), seed=14):
        cfg.write_text(with_value(path, value))
        argv = [command, str(cfg), "--speeds", "10:300:5" if command == "campbell" else "10:300:8"]
        code, out, err = in_process(argv)
        check_outcome(command, code, out, err, f"{'.'.join(map(str, path))} = {value!r}")
        TRIED[command] = TRIED.get(command, 0) + 1


def test_float_limits_through_replay(tmp_path: Path) -> None:
    cfg = tmp_path / "limits.yaml"
    for i, (path, value) in enumerate(sample(scaled(4), seed=1414)):
        cfg.write_text(with_value(path, value))
        out_bag = tmp_path / f"out{i}"
        code, out, err = in_process(["replay", str(SAMPLE_BAG), "--config", str(cfg), "-o", str(out_bag), "--quiet"])
        where = f"{'.'.join(map(str, path))} = {value!r}"
        check_outcome("replay", code, out, err, where)
        if code == 2:
            assert not out_bag.exists(), where
        TRIED["replay"] = TRIED.get("replay", 0) + 1


def test_the_sweep_covers_every_numeric_key() -> None:
    assert len(LEAVES) > 20
    assert {p for p, _ in sample(len(LEAVES), seed=14)} == set(LEAVES)
    assert all(math.isfinite(v) for v in LIMITS)
