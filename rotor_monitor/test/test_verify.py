"""`rotor-monitor replay --verify`: its promise (discrete fields identical, floats within a stated
tolerance), on the shipped sample bag under every OpenBLAS kernel this CPU runs, and on bags whose
recorded states were altered.

Bits are not the promise: OpenBLAS (numpy's LAPACK) picks its kernel for the CPU when it is loaded,
and a replay on another machine gets other bits (docs/recording.md has the figures). The
kernels are forced here with OPENBLAS_CORETYPE in subprocesses, so the evidence does not depend on
which machine CI runs on.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.records import Message

from rotor_monitor.cli import main as cli_main
from rotor_monitor.numerics import Numerics, can_run_kernel, current, is_kernel_name, simd_to_disable
from rotor_monitor.recording.reader import open_reader
from rotor_monitor.recording.repair import _rewrite, bag_files, scan_file
from rotor_monitor.recording.replay import (
    ALERT,
    FLOAT_ATOL,
    FLOAT_RTOL,
    ROTOR_STATE,
    Promise,
    compare_messages,
    compare_with_recorded,
    decoded_topic,
    floats_agree,
    numerics_of,
    relative_difference,
)
from test.installed import console_script
from test.processes import run_together

PACKAGE = Path(__file__).resolve().parent.parent  # the package folder rotor_monitor/ (package.xml, config/)
REPO = PACKAGE.parent  # the repository (bags/, msg_schemas/, scripts/)
SAMPLE = REPO / "bags" / "sample_runup"
EXE = console_script()
#: OpenBLAS kernels to force (numpy's OpenBLAS is DYNAMIC_ARCH). Those this CPU cannot run die with
#: SIGILL (SkylakeX, Cooperlake without AVX-512) and are skipped; those it maps onto another (Zen ->
#: Haswell, Core2 -> Katmai, ...) are run once, under the first name that gives that kernel.
KERNELS = ("Haswell", "SkylakeX", "Sandybridge", "Prescott")  # one per x86 family (all of them: 6 s each)
VERDICT = re.compile(
    r"^verify (\S+): recorded (\d+), replayed (\d+): (identical|equal within tolerance|DIFFERENT)$", re.M
)
PROBE = r"""
import ctypes, glob, os
import numpy as np
a = np.random.default_rng(0).normal(size=(48, 48))
np.linalg.eigvals(a), a @ a  # dgeev and dgemm: an unsupported kernel dies here with SIGILL
libs = glob.glob(os.path.join(os.path.dirname(np.__file__) + ".libs", "libscipy_openblas64_*.so"))
name = "?"
if libs:
    get = ctypes.CDLL(libs[0]).scipy_openblas_get_corename64_
    get.restype = ctypes.c_char_p
    name = get().decode()
print(name)
"""

pytestmark = pytest.mark.skipif(not SAMPLE.is_dir(), reason="bags/sample_runup is not in the tree")


def _env(kernel: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    if kernel is not None:
        env["OPENBLAS_CORETYPE"] = kernel
    return env


@functools.cache
def core_for(kernel: str | None) -> str | None:
    """The OpenBLAS kernel a process runs with OPENBLAS_CORETYPE=kernel (None: unset); None if it dies."""
    proc = subprocess.run([sys.executable, "-c", PROBE], env=_env(kernel), capture_output=True, text=True,
                          timeout=60, check=False)  # fmt: skip
    if proc.returncode < 0:  # killed by a signal: SIGILL, an instruction this CPU lacks
        return None
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


@functools.cache
def recorded_numerics_here() -> bool:
    """Whether this CPU can replay the sample bag with its recording's numerics: its OpenBLAS kernel,
    and its numpy SIMD targets (all of them here, the extra ones disabled)."""
    recorded = numerics_of(SAMPLE)
    here = current()
    runs = core_for(None) == recorded.blas_kernel or can_run_kernel(recorded.blas_kernel)
    simd = recorded.numpy_simd == here.numpy_simd or simd_to_disable(recorded, here) is not None
    return runs and simd and recorded.numpy_version == here.numpy_version


def run_verify(out: Path, kernel: str | None) -> subprocess.CompletedProcess:
    return replays_together([([*EXE, "replay", str(SAMPLE), "-o", str(out), "--verify", "--quiet"], _env(kernel))])[0]


def replays_together(commands: list[tuple[list[str], dict[str, str]]]) -> list[subprocess.CompletedProcess]:
    """Run independent commands (args, env) at once, in fresh processes (cwd the repository), and give
    each its completed process, in order. (CI time: a replay is a single thread; this host has two cores.
    Bits do not depend on what else runs: each process has its own numerics.)"""
    return run_together([args for args, _ in commands], envs=[env for _, env in commands], timeout=300, cwd=REPO)


def replayed_kernels() -> list[str]:
    """The kernels test_sample_bag_verifies_under_each_openblas_kernel replays with (its skips left out)."""
    recorded = numerics_of(SAMPLE).blas_kernel
    default_core = recorded if can_run_kernel(recorded) else core_for(None)
    out: list[str] = []
    for kernel in KERNELS:
        core = core_for(kernel)
        if core is None or core == default_core:
            continue
        if any(core != "?" and core_for(k) == core for k in KERNELS[: KERNELS.index(kernel)]):
            continue
        out.append(kernel)
    return out


def verdicts(stdout: str) -> dict[str, tuple[int, int, str]]:
    return {m[1]: (int(m[2]), int(m[3]), m[4]) for m in VERDICT.finditer(stdout)}


# --------------------------------------------------------------------------- the promise itself


def test_floats_agree_is_the_stated_tolerance() -> None:
    assert (FLOAT_RTOL, FLOAT_ATOL) == (1e-6, 1e-7)
    assert floats_agree(155.3, 155.3 * (1 + 0.9e-6)) and not floats_agree(155.3, 155.3 * (1 + 1.1e-6))
    assert floats_agree(-155.3, -155.3 * (1 + 0.9e-6)) and not floats_agree(155.3, -155.3)
    assert floats_agree(0.0, 0.9e-7) and floats_agree(1e-8, -8e-8) and not floats_agree(0.0, 1.1e-7)
    assert floats_agree(0.0, -0.0) and floats_agree(math.nan, math.nan)
    assert not floats_agree(math.nan, 0.0) and not floats_agree(1.0, math.nan)
    assert floats_agree(math.inf, math.inf) and not floats_agree(math.inf, -math.inf)
    assert not floats_agree(math.inf, 1e308) and not floats_agree(-1e308, -math.inf)
    assert relative_difference(2.0, 1.0) == 0.5 and relative_difference(math.nan, math.nan) == 0.0
    assert relative_difference(math.nan, 1.0) == math.inf == relative_difference(math.inf, 1.0)


def test_the_promise_is_the_bits_only_for_the_same_known_numerics() -> None:
    here = Numerics("Haswell", "X86_V3", "2.4.6")
    assert Promise(here, here).exact and Promise(here, Numerics("Haswell", "X86_V3", "2.4.6")).exact
    for other in (dataclasses.replace(here, blas_kernel="Sandybridge"), dataclasses.replace(here, numpy_simd="X86_V4"),
                  dataclasses.replace(here, numpy_version="2.4.7"), None):  # fmt: skip
        assert not Promise(here, other).exact and not Promise(other, here).exact
    unknown = dataclasses.replace(here, blas_kernel="unknown")
    assert not Promise(unknown, unknown).exact
    assert "floats within 1e-06 relative" in Promise(None, here).text()
    assert "every float bit-equal" in Promise(here, here).text()
    assert Numerics.from_custom_data(here.custom_data()) == here and Numerics.from_custom_data({}) is None


@pytest.fixture(scope="module")
def states() -> list:
    return decoded_topic(SAMPLE, ROTOR_STATE)


def _with(msg: object, path: str, value: object) -> object:
    """A copy of a decoded message with the field at ``path`` ("a.b[2].c") set to ``value``."""
    head, _, rest = path.partition(".")
    name, _, index = head.partition("[")
    old = getattr(msg, name)
    if index:
        items = list(old)
        i = int(index.rstrip("]"))
        items[i] = _with(items[i], rest, value) if rest else value
        new = items
    else:
        new = _with(old, rest, value) if rest else value
    return dataclasses.replace(msg, **{name: new})


def _get(msg: object, path: str) -> object:
    for part in re.findall(r"[^.\[\]]+", path):
        msg = msg[int(part)] if part.isdigit() else getattr(msg, part)
    return msg


def test_a_copy_is_identical_and_every_float_is_compared(states) -> None:
    result = compare_messages(ROTOR_STATE, states, list(states))
    assert result.bit_identical and result.ok and result.largest is None and result.first_discrete is None
    assert result.floats > 60 * len(states)  # bearings, modes and criticals: every float field is walked
    assert "identical" in result.text()


@pytest.mark.parametrize(
    ("path", "value"),
    [
        ("nearest_modes[1].whirl", "mixed"),  # a string
        ("nearest_modes[2].branch", 99),  # an integer
        ("level", 3),  # a level
        ("has_critical_below", False),  # a flag
        ("active_alerts[0]", "NOT_AN_ALERT"),  # a code in a list of strings
        ("bearings", []),  # an array's length
        ("header.stamp.nanosec", 1),  # the stamp
    ],
)
def test_any_discrete_difference_fails_and_is_named(states, path, value) -> None:
    k = 650  # above the first critical: every field is filled in
    assert _get(states[k], path) != value
    changed = [*states[:k], _with(states[k], path, value), *states[k + 1 :]]
    result = compare_messages(ROTOR_STATE, changed, states)
    assert not result.ok and result.discrete_differences == 1 and result.floats_outside == 0
    assert result.first_discrete.index == k
    assert result.first_discrete.path == (path if path != "bearings" else "bearings.(length)")
    assert f"message {k} {result.first_discrete.path}: " in result.text() and "DIFFERENT" in result.text()


def test_floats_within_the_tolerance_pass_and_the_largest_is_named(states) -> None:
    k, path = 400, "critical_above.speed_rad_s"
    value = _get(states[k], path)
    changed = [*states[:k], _with(states[k], path, value * (1 + 5e-7)), *states[k + 1 :]]
    result = compare_messages(ROTOR_STATE, changed, states)
    assert result.ok and not result.bit_identical and result.floats_differing == 1
    assert (result.largest.index, result.largest.path) == (k, path)
    assert result.largest.relative == pytest.approx(5e-7, rel=1e-3)
    assert "equal within tolerance" in result.text() and f"largest difference: message {k} {path}:" in result.text()


def test_the_absolute_floor_covers_small_values_only(states) -> None:
    """Below FLOAT_ATOL / FLOAT_RTOL (0.1) the floor decides: a damping ratio of 1.4e-3 may move by
    1e-5 of itself (1.4e-8), not by 1e-4 (1.4e-7)."""
    k, path = 450, "nearest_modes[0].damping_ratio"
    zeta = _get(states[k], path)
    assert 1e-3 < zeta < 2e-3
    for factor, ok in ((1 + 1e-5, True), (1 + 1e-4, False)):
        changed = [*states[:k], _with(states[k], path, zeta * factor), *states[k + 1 :]]
        assert compare_messages(ROTOR_STATE, states, changed).ok is ok


@pytest.mark.parametrize(
    ("path", "factor"),
    [("critical_above.speed_rad_s", 1 + 2e-6), ("nearest_modes[0].damping_ratio", 1 + 1e-3),
     ("bearings[1].kxy_n_m", 1 - 1e-6 * 1.5), ("instability_onset_rad_s", math.nan)],
)  # fmt: skip
def test_floats_beyond_the_tolerance_fail_and_are_named(states, path, factor) -> None:
    k = 450
    value = _get(states[k], path)
    changed = [*states[:k], _with(states[k], path, value * factor), *states[k + 1 :]]
    result = compare_messages(ROTOR_STATE, states, changed)
    assert not result.ok and result.discrete_differences == 0 and result.floats_outside == 1
    assert (result.first_float_outside.index, result.first_float_outside.path) == (k, path)
    assert f"first outside tolerance: message {k} {path}: " in result.text()


def test_a_missing_message_is_a_difference(states) -> None:
    result = compare_messages(ROTOR_STATE, states, states[:-1])
    assert not result.ok and result.first_discrete.path == "(number of messages)"
    assert (result.first_discrete.recorded, result.first_discrete.replayed) == (len(states), len(states) - 1)


# --------------------------------------------------------------------------- the command line, real files


@pytest.fixture(scope="module")
def kernel_runs(tmp_path_factory) -> dict[str | None, tuple[subprocess.CompletedProcess, Path]]:
    """`replay --verify` of the sample bag as a user runs it (None) and forced to each other kernel this
    CPU runs, all at once; each test reads the replays it checks (a forced one also serves as the bag
    recorded with another kernel in test_a_replay_runs_with_the_recording_s_kernel_and_gives_its_bits)."""
    root = tmp_path_factory.mktemp("verify")
    kernels: list[str | None] = [None, *replayed_kernels()]
    outs = [root / (kernel or "default") for kernel in kernels]
    procs = replays_together([([*EXE, "replay", str(SAMPLE), "-o", str(out), "--verify", "--quiet"], _env(kernel))
                          for kernel, out in zip(kernels, outs)])  # fmt: skip
    return {kernel: (proc, out) for kernel, proc, out in zip(kernels, procs, outs)}


@pytest.fixture(scope="module")
def default_run(kernel_runs) -> tuple[subprocess.CompletedProcess, Path]:
    return kernel_runs[None]


def test_readme_verify_of_the_sample_bag_passes(default_run) -> None:
    """The docs' command (docs/recording.md), as a user runs it: exit 0, the promise and a verdict per
    message type. The sample was recorded with the Haswell kernel and numpy's X86_V3 (AVX2) SIMD
    targets: where this CPU has both (any x86-64 with AVX2; on one with AVX-512 the extra targets are
    disabled), the replay runs with them and the promise is bit-equality; elsewhere, the stated
    tolerance."""
    proc, _ = default_run
    assert proc.returncode == 0, proc.stdout + proc.stderr
    found = verdicts(proc.stdout)
    assert set(found) == {ROTOR_STATE, ALERT}, proc.stdout
    assert found[ROTOR_STATE][:2] == (701, 701) and found[ALERT][0] == found[ALERT][1] > 0
    recorded = numerics_of(SAMPLE)
    assert recorded is not None and recorded.blas_kernel == "Haswell", recorded
    if recorded_numerics_here():
        assert "verify: recorded and replayed with OpenBLAS Haswell kernel" in proc.stdout, proc.stdout
        assert "every float bit-equal (same numerics)" in proc.stdout
        assert {v for _, _, v in found.values()} == {"identical"}, proc.stdout
    else:  # a CPU without AVX2
        assert "verify: discrete fields identical, floats within 1e-06 relative" in proc.stdout
        assert {v for _, _, v in found.values()} <= {"identical", "equal within tolerance"}


@pytest.mark.parametrize("kernel", KERNELS)
def test_sample_bag_verifies_under_each_openblas_kernel(kernel, default_run, kernel_runs) -> None:
    """--verify passes under every kernel this CPU runs, and each of them really gave other bits."""
    core = core_for(kernel)
    if core is None:
        pytest.skip(f"this CPU cannot run OpenBLAS's {kernel} kernel (SIGILL)")
    # the default run replays with the recording's kernel where this CPU runs it, else with its own
    recorded = numerics_of(SAMPLE).blas_kernel
    default_core = recorded if can_run_kernel(recorded) else core_for(None)
    if core == default_core:
        pytest.skip(f"OPENBLAS_CORETYPE={kernel} runs the {core} kernel, as the default replay does")
    before = KERNELS[: KERNELS.index(kernel)]
    same = next((k for k in before if core != "?" and core_for(k) == core), None)
    if same is not None:
        pytest.skip(f"OPENBLAS_CORETYPE={kernel} runs the {core} kernel here, as {same} does")
    assert kernel in replayed_kernels()
    proc, out = kernel_runs[kernel]
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert set(verdicts(proc.stdout)) == {ROTOR_STATE, ALERT}, proc.stdout
    # The forced kernel changed bits (else this test proves nothing), within the promise.
    against_default = compare_with_recorded(default_run[1], out)[ROTOR_STATE]
    assert against_default.ok and against_default.floats_differing > 0, against_default.text()


def tampered_bag(src: Path, dst: Path, changes: dict[tuple[int, str], object]) -> dict[tuple[int, str], object]:
    """A copy of the session bag ``src`` whose RotorState number i has ``change(value)`` at the field
    ``path`` for each ``(i, path): change``: decoded and re-encoded with rosbags (which gives the
    recorded CDR back byte for byte), every other record kept (the recorded config, metadata,
    schemas), written with the MCAP writer of `bag repair`. Returns the original values."""
    reader = open_reader(src)
    typestore = reader.typestore
    reader.close()
    dst.mkdir()
    original = {}
    offset = 0
    for file in bag_files(src):
        records: list = []
        scan = scan_file(file, collect=records)
        assert scan.complete
        channels = {cid for cid, ch in scan.channels.items() if ch.topic == "/rotor_monitor/state"}
        found = sorted(
            (r.log_time, k) for k, r in enumerate(records) if isinstance(r, Message) and r.channel_id in channels
        )
        for (index, path), change in changes.items():
            if offset <= index < offset + len(found):
                k = found[index - offset][1]
                msg = typestore.deserialize_cdr(records[k].data, ROTOR_STATE)
                original[index, path] = _get(msg, path)
                data = bytes(typestore.serialize_cdr(_with(msg, path, change(original[index, path])), ROTOR_STATE))
                records[k] = dataclasses.replace(records[k], data=data)
        offset += len(found)
        _rewrite(records, dst / file.name, scan.compression)
    shutil.copy(src / "metadata.yaml", dst / "metadata.yaml")
    assert original.keys() == changes.keys()
    return original


def test_verify_fails_on_a_bag_with_altered_states_and_names_the_fields(tmp_path, capsys) -> None:
    """Recorded state 333 says another whirl, state 400 a critical speed 1e-5 higher (10 x the
    tolerance): --verify exits 1 and names both, each with its message index and field path."""
    whirl, speed = (333, "nearest_modes[1].whirl"), (400, "critical_above.speed_rad_s")
    changes = {whirl: lambda w: "backward" if w == "forward" else "forward", speed: lambda v: v * (1 + 1e-5)}
    bad = tmp_path / "altered"
    original = tampered_bag(SAMPLE, bad, changes)
    recorded = decoded_topic(bad, ROTOR_STATE)
    assert _get(recorded[333], whirl[1]) != original[whirl] and _get(recorded[400], speed[1]) != original[speed]
    assert cli_main(["replay", str(bad), "-o", str(tmp_path / "out"), "--verify", "--quiet"]) == 1
    captured = capsys.readouterr()
    assert "replay differs from the recording" in captured.err
    assert verdicts(captured.out)[ROTOR_STATE][2] == "DIFFERENT"
    assert verdicts(captured.out)[ALERT][2] in ("identical", "equal within tolerance")
    lines = captured.out.splitlines()
    discrete = next(line for line in lines if "discrete fields:" in line)
    assert discrete.endswith(f"1 differ, the first: message 333 {whirl[1]}: "
                             f"{changes[whirl](original[whirl])!r} recorded, {original[whirl]!r} replayed")  # fmt: skip
    outside = next(line for line in lines if "first outside tolerance:" in line)
    assert f"message 400 {speed[1]}: {changes[speed](original[speed])!r} recorded, " in outside
    assert "floats: " in captured.out and ", 1 outside tolerance" in captured.out


# --------------------------------------------------------------------------- same numerics, same bits


def _other_kernel() -> str | None:
    """A kernel this CPU runs that is not the one OpenBLAS picks here (None: there is none)."""
    default = core_for(None)
    return next((k for k in KERNELS if core_for(k) not in (None, default)), None)


def test_a_replay_runs_with_the_recording_s_kernel_and_gives_its_bits(kernel_runs, tmp_path) -> None:
    """A bag recorded with another OpenBLAS kernel (a replay forced to it: a session bag like the
    node's) is replayed, by the plain command, with that kernel: bit-equal, and it says so; with
    --native-kernel, this CPU's kernel: other bits, within the tolerance."""
    kernel = _other_kernel()
    if kernel is None:
        pytest.skip("this CPU runs a single OpenBLAS kernel")
    if kernel in kernel_runs:  # the forced replay test_sample_bag_verifies_under_each_openblas_kernel checks
        proc, forced = kernel_runs[kernel]
    else:  # its kernel maps onto another one's here
        forced = tmp_path / "forced"
        proc = run_verify(forced, kernel)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert numerics_of(forced).blas_kernel == core_for(kernel)
    again, native = tmp_path / "again", tmp_path / "native"
    plain = [*EXE, "replay", str(forced), "-o", str(again), "--verify", "--quiet"]
    args = [*EXE, "replay", str(forced), "-o", str(native), "--verify", "--quiet", "--native-kernel"]
    proc, native_proc = replays_together([(plain, _env(None)), (args, _env(None))])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"running with the recording's OpenBLAS {core_for(kernel)} kernel" in proc.stderr, proc.stderr
    assert f"verify: recorded and replayed with OpenBLAS {core_for(kernel)} kernel" in proc.stdout, proc.stdout
    assert {v for _, _, v in verdicts(proc.stdout).values()} == {"identical"}, proc.stdout
    proc = native_proc
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "running with the recording's" not in proc.stderr
    assert "floats within 1e-06 relative" in proc.stdout
    states = compare_with_recorded(forced, native)[ROTOR_STATE]
    assert not states.exact and states.ok and states.floats_differing > 0, states.text()


def test_same_numerics_promise_bit_equality_and_a_last_bit_fails(tmp_path) -> None:
    """Under the recording's numerics one float one unit in the last place off is a difference (the
    tolerance would let it pass): --verify exits 1 and names it. The command, as a user runs it: it
    re-runs itself with the recording's numerics."""
    if not recorded_numerics_here():
        pytest.skip("this CPU cannot replay with the sample's numerics (Haswell kernel, AVX2)")
    path = (200, "critical_above.speed_rad_s")
    bad = tmp_path / "one_ulp"
    original = tampered_bag(SAMPLE, bad, {path: lambda v: math.nextafter(v, math.inf)})
    args = [*EXE, "replay", str(bad), "-o", str(tmp_path / "out"), "--verify", "--quiet"]
    proc = subprocess.run(args, env=_env(None), capture_output=True, text=True, timeout=300, cwd=REPO, check=False)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    out = proc.stdout
    assert "every float bit-equal (same numerics)" in out, out
    assert verdicts(out)[ROTOR_STATE][2] == "DIFFERENT", out
    assert re.search(r"floats: 1 of \d+ not bit-equal, 0 outside tolerance", out), out
    assert f"largest difference: message 200 {path[1]}: " in out and repr(original[path]) in out, out


def test_simd_to_disable_gives_the_recorded_targets_only_where_this_cpu_has_them() -> None:
    here = Numerics("SkylakeX", "X86_V3 X86_V4 AVX512_ICL", "2.4.6")
    assert simd_to_disable(Numerics("Haswell", "X86_V3", "2.4.6"), here) == "X86_V4 AVX512_ICL"
    assert simd_to_disable(Numerics("Haswell", "", "2.4.6"), here) == "X86_V3 X86_V4 AVX512_ICL"  # baseline
    assert simd_to_disable(here, here) is None  # nothing to disable
    assert simd_to_disable(Numerics("Haswell", "X86_V3 AVX512_SPR", "2.4.6"), here) is None  # one this CPU lacks
    assert simd_to_disable(Numerics("Haswell", "X86_V3", "2.4.7"), here) is None  # another numpy
    assert simd_to_disable(Numerics("Haswell", "unknown", "2.4.6"), here) is None


RECORD = r"""
import sys
from pathlib import Path
from rotor_monitor.recording.synthetic import record_synthetic_session
print(record_synthetic_session(Path(sys.argv[1]), config_path=Path(sys.argv[2]), profile=((0.0, 140.0), (0.5, 170.0)),
                               name="fewer_simd"))
"""


def test_a_bag_recorded_with_fewer_simd_targets_replays_with_them_bit_equal(tmp_path) -> None:
    """A session recorded by a process whose numpy had every dispatched SIMD target disabled (as on an
    older CPU) is replayed by the plain command with those disabled too: the same numerics, every float
    bit-equal. With --native-kernel: this CPU's targets, under the tolerance."""
    targets = current().numpy_simd
    if not targets or targets == "unknown":
        pytest.skip("numpy dispatches no SIMD target on this CPU")
    env = {**_env(None), "NPY_DISABLE_CPU_FEATURES": targets}
    proc = subprocess.run([sys.executable, "-c", RECORD, str(tmp_path), str(PACKAGE / "config" / "pump_rotor.yaml")],
                          env=env, capture_output=True, text=True, timeout=300, cwd=REPO, check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    session = Path(proc.stdout.strip().splitlines()[-1])
    assert numerics_of(session).numpy_simd == ""  # the recording knew it ran without them
    plain = [*EXE, "replay", str(session), "-o", str(tmp_path / "out"), "--verify", "--quiet"]
    args = [*EXE, "replay", str(session), "-o", str(tmp_path / "native"), "--verify", "--quiet", "--native-kernel"]
    proc, native_proc = replays_together([(plain, _env(None)), (args, _env(None))])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"numpy SIMD baseline (NPY_DISABLE_CPU_FEATURES={targets})" in proc.stderr, proc.stderr
    assert "every float bit-equal (same numerics)" in proc.stdout, proc.stdout
    assert {v for _, _, v in verdicts(proc.stdout).values()} == {"identical"}, proc.stdout
    proc = native_proc
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "running with the recording's" not in proc.stderr and "floats within 1e-06 relative" in proc.stdout


CHURN = r"""
import random, sys
import numpy as np
seed = int(sys.argv[1])
rng = random.Random(seed)
kept = []
for _ in range(rng.randrange(50, 400)):  # a heap history of its own: arrays and buffers of random sizes
    a = np.empty(rng.randrange(1, 20000), dtype=rng.choice([np.float64, np.uint8, np.complex128]))
    if rng.random() < 0.5:
        kept.append(a)
    kept.append(bytearray(rng.randrange(1, 5000)))
offset = np.zeros(rng.randrange(1, 64), dtype=np.uint8)  # and a shifted allocator state
from rotor_monitor.cli import main
sys.exit(main(["replay", sys.argv[2], "-o", sys.argv[3], "--verify", "--quiet"]))
"""


def test_eight_fresh_processes_give_the_recorded_bits(tmp_path) -> None:
    """A session recorded here (a run-up through the first critical, 151 samples, in this process)
    replayed in 8 fresh processes, each after a different allocation history (so every array LAPACK
    gets sits elsewhere): every one bit-equal to the recording, the promise for the same numerics."""
    from rotor_monitor.recording.synthetic import record_synthetic_session

    session = record_synthetic_session(tmp_path, config_path=PACKAGE / "config" / "pump_rotor.yaml",
                                       profile=((0.0, 140.0), (1.5, 170.0)), name="runup")  # fmt: skip
    commands = [[sys.executable, "-c", CHURN, str(seed), str(session), str(tmp_path / f"p{seed}")] for seed in range(8)]
    results = run_together(commands, envs=[_env(None)] * 8, at_a_time=2, timeout=300, cwd=REPO)  # the two cores
    assert len(results) == 8
    for result in results:
        code, out, err = result.returncode, result.stdout, result.stderr
        assert code == 0, out + err
        assert "every float bit-equal (same numerics)" in out, out
        found = verdicts(out)
        assert found[ROTOR_STATE] == (151, 151, "identical") and found[ALERT][2] == "identical", out
        assert found[ALERT][0] > 0, out


def test_a_bag_s_kernel_name_is_only_ever_a_name(tmp_path) -> None:
    """The recorded kernel goes into OPENBLAS_CORETYPE only if it is a name: a hostile value in a bag's
    metadata is said and the replay runs with this CPU's kernel, under the tolerance."""
    assert is_kernel_name("Haswell") and is_kernel_name("SkylakeX") and is_kernel_name("Zen")
    for bad in ("", "Has well", "Haswell; rm -rf /", "../x", "7up", "A" * 40, "Haswell\n"):
        assert not is_kernel_name(bad), bad
    bag = tmp_path / "hostile"
    shutil.copytree(SAMPLE, bag)
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("rotor_monitor.blas_kernel: Haswell",
                                             "rotor_monitor.blas_kernel: 'Haswell; echo pwned'"))  # fmt: skip
    assert numerics_of(bag).blas_kernel == "Haswell; echo pwned"
    args = [*EXE, "replay", str(bag), "-o", str(tmp_path / "out"), "--verify", "--quiet"]
    proc = subprocess.run(args, env=_env(None), capture_output=True, text=True, timeout=300, cwd=REPO, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "the bag's OpenBLAS kernel 'Haswell; echo pwned' is not a kernel name" in proc.stderr, proc.stderr
    assert not re.search(r"^pwned$", proc.stdout + proc.stderr, re.M)  # nothing ran it
    assert "floats within 1e-06 relative" in proc.stdout, proc.stdout
