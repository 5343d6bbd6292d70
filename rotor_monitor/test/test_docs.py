"""Every command shown in README.md and docs/*.md is exercised, so none goes stale.

The convention every page follows (README.md included):

- A fenced ```bash block is a command block. ``test_command_block`` runs it, unless the line just
  before its opening fence is ``<!-- tested-by: test/FILE.py::TEST_NAME -->``: then that test
  exercises what the block shows, and ``test_a_marked_block_names_an_existing_test`` checks that the
  test exists (FILE parsed with ast; ``Class::name`` for a method). A marker is for what cannot run
  inside the suite (the two top-level commands, ``ros2 ...`` of a full ROS install, a node left
  running, another machine, long runs); prefer a real command with small arguments.
- A ```text block right after a command block (nothing but blank lines between) is that command's
  output example. Each of its lines must appear in the block's output (stdout and stderr together),
  in that order; a line ``...`` stands for any lines, ``...`` inside a line for any text; a number
  with a decimal point or an exponent matches to its last printed digit, everything else exactly
  (runs of spaces count as one). Other ```text blocks (and ```yaml, ```python, ...) are not run.
- No other fence language holds commands: ```sh, ```console, ```shell and unlabelled fences are
  refused, so that no command escapes this test.

How a block runs: ``bash -e -o pipefail`` on its text, stderr merged into stdout, in a fresh copy of
the repository whose ``.venv`` is a link to this one (so nothing in the tree is written; outputs go
to the copy's ``out/`` and ``bags/``), with ``.venv/bin`` first on PATH and the project's DDS
environment (``rotor_monitor/ros/dds_env.py``), inside a fresh network + mount namespace (only
``lo``, a private ``/dev/shm``: ``test/ros/harness.py``). A block that uses ROS must also
``source scripts/env.sh`` itself, as a reader must; without namespaces (not root) such blocks are
skipped. Blocks that call ``scripts/setup.sh``, ``scripts/main.sh``, ``scripts/test.sh`` or
``bench/run`` must carry a marker: in the copy they would set up the linked venv.

Paths: every repository path in backticks in a page's prose or in a marked block, and every relative
link, must exist (``test_the_paths_and_links_in_the_docs_exist`` names page, line and path), so a
moved file fails here until the docs follow.
"""

from __future__ import annotations

import ast
import contextlib
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from rotor_monitor.ros.dds_env import with_dds_env
from test.ros.harness import CLI_CODE, DDS_ENV, RosNamespace, namespaces_available

# The repository root: the nearest folder above this file with the README and docs/ (the test
# folder may move inside a package folder; the docs' paths stay relative to the root).
REPO = next(
    (p for p in Path(__file__).resolve().parents if (p / "README.md").is_file() and (p / "docs").is_dir()),
    Path(__file__).resolve().parent.parent,
)
VENV = REPO / ".venv"
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]

COMMAND_LANGUAGES = {"bash"}
OTHER_LANGUAGES = {"text", "yaml", "json", "xml", "python", "toml", "ini", "cmake"}
MARKER = re.compile(r"^\s*<!--\s*tested-by:\s*(\S+?)\s*-->\s*$")
FENCE = re.compile(r"^(\s*)```\s*([^`\s]*)\s*$")
# A command of the project that starts a DDS participant (run --list-parameters does not).
USES_ROS = re.compile(r"rotor-monitor\s+(run(?!\s+--list-parameters)|simulate|echo|record|demo)\b|--publish\b|\bros2\s")
SETS_UP = re.compile(r"scripts/(setup|main|test)\.sh|bench/run\b")
BLOCK_TIMEOUT_S = 150.0
# Top-level folders a repository path in the docs starts with (a path under them must exist).
ROOTS = ("config", "bags", "scripts", "test", "bench", "rotor_monitor", "msg_schemas", "docs", ".ci", "resource",
         "launch")  # fmt: skip
# Pages linked before they are written (none now).
PENDING: set[Path] = set()


@dataclass(frozen=True)
class Block:
    """One fenced block of a page."""

    page: Path
    line: int  # 1-based line of the opening fence
    language: str
    text: str  # dedented content, ending in a newline
    marker: str | None  # "test/FILE.py::NAME" from the line before the fence
    end: int  # 1-based line of the closing fence

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(REPO)}:{self.line}"


def parse_page(page: Path) -> tuple[list[Block], list[tuple[int, str]]]:
    """The page's fenced blocks, and its lines outside them (number, text)."""
    lines = page.read_text().splitlines()
    blocks: list[Block] = []
    prose: list[tuple[int, str]] = []
    i = 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match:
            prose.append((i + 1, lines[i]))
            i += 1
            continue
        indent, language = match.group(1), match.group(2)
        start = i
        body: list[str] = []
        i += 1
        while i < len(lines) and lines[i].strip() != "```":
            body.append(lines[i][len(indent) :] if lines[i].startswith(indent) else lines[i].lstrip())
            i += 1
        if i == len(lines):
            raise AssertionError(f"{page.relative_to(REPO)}:{start + 1}: a fence that is never closed")
        marker = MARKER.match(lines[start - 1]) if start > 0 else None
        blocks.append(Block(page, start + 1, language, "\n".join(body) + "\n", marker and marker.group(1), i + 1))
        i += 1
    return blocks, prose


def output_of(block: Block, blocks: list[Block]) -> Block | None:
    """The ```text block right after a command block (only blank lines between), if any."""
    lines = block.page.read_text().splitlines()
    k = blocks.index(block)
    if k + 1 == len(blocks) or blocks[k + 1].language != "text":
        return None
    following = blocks[k + 1]
    between = lines[block.end : following.line - 1]
    return following if all(not line.strip() for line in between) else None


def all_blocks() -> list[tuple[Block, Block | None]]:
    found = []
    for page in PAGES:
        blocks, _ = parse_page(page)
        found += [(b, output_of(b, blocks)) for b in blocks if b.language in COMMAND_LANGUAGES]
    return found


COMMANDS = all_blocks()
RUNNABLE = [(b, out) for b, out in COMMANDS if b.marker is None]
MARKED = [b for b, _ in COMMANDS if b.marker is not None]


def blocks_tested_by(name: str) -> list[Block]:
    """The command blocks whose marker names ``name`` of this file."""
    here = Path(__file__).resolve().relative_to(REPO).as_posix()
    found = [b for b in MARKED if b.marker == f"{here}::{name}"]
    assert found, f"no block in the docs is marked tested-by {here}::{name}"
    return found


# --------------------------------------------------------------------------- matching output


NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _number_matches(expected: str, actual: str) -> bool:
    """An integer exactly; a decimal or exponent number to its last printed digit."""
    if not re.search(r"[.eE]", expected):
        return expected == actual
    mantissa, _, exponent = expected.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    unit = 10.0 ** ((int(exponent) if exponent else 0) - decimals)
    return abs(float(expected) - float(actual)) <= unit * (1 + 1e-9)


def line_matches(expected: str, actual: str) -> bool:
    """Whether an output line matches an example line (see the module's docstring)."""
    e, a = " ".join(expected.split()), " ".join(actual.split())
    if "..." in e:
        return re.fullmatch(".*".join(re.escape(part) for part in e.split("...")), a) is not None
    e_numbers, a_numbers = NUMBER.findall(e), NUMBER.findall(a)
    if NUMBER.sub("#", e) != NUMBER.sub("#", a) or len(e_numbers) != len(a_numbers):
        return False
    return all(_number_matches(x, y) for x, y in zip(e_numbers, a_numbers))


def missing_output(example: str, output: str) -> str | None:
    """The first example line not found in order in ``output`` (None: all found)."""
    actual = output.splitlines()
    position = 0
    for line in example.splitlines():
        if not line.strip() or line.strip() == "...":
            continue
        for k in range(position, len(actual)):
            if line_matches(line, actual[k]):
                position = k + 1
                break
        else:
            return line
    return None


def test_the_output_matcher_matches_and_fails() -> None:
    """The matcher this file relies on: digits to the printed precision, text exactly, order kept."""
    assert line_matches("  1x     155.307    0.00135", "1x 155.3074 0.001349")
    assert not line_matches("1x 155.307", "1x 155.309")
    assert not line_matches("recorded 701, replayed 701", "recorded 701, replayed 700")
    assert line_matches("2.4735e+07 -6.4634e+05", "2.47354e+07 -6.46338e+05")
    assert not line_matches("2.4735e+07", "2.4745e+07")
    assert not line_matches("level ERROR", "level WARN")
    assert line_matches("floats: ... of 147 not bit-equal", "floats: 55 of 147 not bit-equal")
    assert not line_matches("floats: ... of 147 not bit-equal", "floats: 55 of 148 not bit-equal")
    assert missing_output("a 1\n...\nc 3\n", "x\na 1\nb 2\nc 3\n") is None
    assert missing_output("c 3\na 1\n", "a 1\nc 3\n") == "a 1"  # order matters


# --------------------------------------------------------------------------- the convention


def test_every_page_follows_the_convention() -> None:
    """Fence languages, markers only before command blocks, ROS blocks source env.sh, no set-up in a copy."""
    problems = []
    for page in PAGES:
        blocks, prose = parse_page(page)
        lines = page.read_text().splitlines()
        marker_lines = {b.line - 1 for b in blocks if b.marker}
        for number, text in prose:
            if MARKER.match(text) and number not in marker_lines:
                problems.append(f"{page.relative_to(REPO)}:{number}: a tested-by marker not right before a fence")
        for b in blocks:
            if b.language not in COMMAND_LANGUAGES | OTHER_LANGUAGES:
                problems.append(f"{b.where}: fence language {b.language!r}: use bash (commands) or text (output)")
            if b.marker and b.language not in COMMAND_LANGUAGES:
                problems.append(f"{b.where}: a tested-by marker before a {b.language} block")
            if b.language in COMMAND_LANGUAGES and b.marker is None:
                if USES_ROS.search(b.text) and "source scripts/env.sh" not in b.text:
                    problems.append(f"{b.where}: a ROS command without `source scripts/env.sh` before it")
                if SETS_UP.search(b.text):
                    problems.append(f"{b.where}: sets up the venv (setup.sh, main.sh, test.sh, bench/run): mark it")
        assert lines, page
    assert not problems, "\n".join(problems)
    assert RUNNABLE and MARKED, "the parser found no command blocks"


def _defines(path: Path, name: str) -> bool:
    tree = ast.parse(path.read_text(), filename=str(path))
    owner, _, function = name.rpartition("::")
    scope: list[ast.stmt] = tree.body
    if owner:
        classes = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == owner]
        if not classes:
            return False
        scope = classes[0].body
    return any(isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) and n.name == function for n in scope)


@pytest.mark.parametrize("block", MARKED, ids=[b.where for b in MARKED])
def test_a_marked_block_names_an_existing_test(block: Block) -> None:
    file, sep, name = block.marker.partition("::")
    assert sep and name.startswith(("test_", "Test")), f"{block.where}: marker {block.marker!r} is not FILE::TEST"
    path = REPO / file
    assert path.is_file(), f"{block.where}: tested-by names {file}, which does not exist"
    assert name.rpartition("::")[2].startswith("test_"), f"{block.where}: {name!r} is not a test function"
    assert _defines(path, name), f"{block.where}: tested-by names {name} in {file}, which does not define it"


def _code_spans(text: str) -> list[str]:
    return re.findall(r"`([^`\n]+)`", text)


def _repo_paths(text: str) -> list[str]:
    """Tokens of ``text`` that name a path under one of the repository's top-level folders."""
    paths = []
    for token in text.split():
        token = token.split("::")[0].strip("()[]{},;:'\"").rstrip(".")
        if any(c in token for c in "<>*$~=") or "/" not in token or token.startswith(("/", "http")):
            continue
        if token.split("/", 1)[0] in ROOTS:
            paths.append(token)
    return paths


def _slug(heading: str) -> str:
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_the_paths_and_links_in_the_docs_exist() -> None:
    stale = []
    for page in PAGES:
        blocks, prose = parse_page(page)
        named = [(n, p) for n, line in prose for span in _code_spans(line) for p in _repo_paths(span)]
        named += [(b.line, p) for b in blocks if b.marker for p in _repo_paths(b.text)]
        for number, path in named:
            if not (REPO / path).exists():
                stale.append(f"{page.relative_to(REPO)}:{number}: `{path}` does not exist")
        for number, line in prose:
            for target in re.findall(r"\]\(([^)\s]+)\)", line):
                if re.match(r"[a-z]+:", target):
                    continue
                file, _, anchor = target.partition("#")
                path = (page.parent / file).resolve() if file else page
                if not path.exists():
                    if path not in PENDING:
                        stale.append(f"{page.relative_to(REPO)}:{number}: link to {target}, which does not exist")
                    continue
                if anchor and path.suffix == ".md":
                    slugs = {_slug(h) for h in re.findall(r"^#+ (.+)$", path.read_text(), re.M)}
                    if anchor not in slugs:
                        stale.append(f"{page.relative_to(REPO)}:{number}: link to {target}: no such heading")
    assert not stale, "\n".join(stale)


# --------------------------------------------------------------------------- running the blocks


def _ignore(folder: str, names: list[str]) -> set[str]:
    """What a copy of the repository leaves out: the venv, builds, caches, sessions and outputs."""
    if Path(folder).resolve() == REPO:
        return {n for n in names if n in {".venv", ".git", "build", "install", "log", "out"} or n.endswith(".egg-info")}
    if Path(folder).resolve() == REPO / "bags":
        return {n for n in names if n != "sample_runup"}
    return {n for n in names if n in {"__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis"}}


def repo_copy(where: Path) -> Path:
    """A copy of the working tree (files as they are now) whose .venv links to this repository's."""
    copy = where / "repo"
    shutil.copytree(REPO, copy, ignore=_ignore, symlinks=True)
    (copy / ".venv").symlink_to(VENV)
    return copy


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)


def run_block(block: Block, tmp_path: Path) -> tuple[int, str]:
    """Run a command block as the module's docstring says; (exit status, output)."""
    copy = repo_copy(tmp_path)
    script = tmp_path / "block.sh"
    script.write_text(block.text)
    # setsid: the block's shell leads a process group of its own, so whatever it left running in the
    # background is killed with it.
    command = ["setsid", "bash", "-c", 'exec 2>&1; exec bash -e -o pipefail "$0"', str(script)]
    path = f"{copy / '.venv' / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"
    if namespaces_available():
        ns = RosNamespace(tmp_path / "ns")
        try:
            proc = ns.start(command, name="block", env={"PATH": path, "OPENBLAS_CORETYPE": None}, cwd=copy)
            try:
                status = proc.wait(BLOCK_TIMEOUT_S)
            finally:
                _kill_group(proc.popen.pid)
            return status, proc.stdout
        finally:
            ns.close()
    if USES_ROS.search(block.text):
        pytest.skip("a ROS block runs only in a fresh network namespace (root with unshare -n -m and nsenter)")
    env = with_dds_env({**os.environ, **DDS_ENV, "PATH": path})
    env.pop("OPENBLAS_CORETYPE", None)
    env.pop("ROS_DOMAIN_ID", None)
    proc = subprocess.Popen(command, cwd=copy, env=env, stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=BLOCK_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        _kill_group(proc.pid)
        out, _ = proc.communicate()
        raise AssertionError(f"{block.where}: no end within {BLOCK_TIMEOUT_S:g} s:\n{out[-4000:]}") from None
    finally:
        _kill_group(proc.pid)
    return proc.returncode, out


# CI time: the selected blocks run two at a time (this host has two cores), each as run_block runs it
# alone: a copy of the repository, a network + mount namespace and a process group of its own, so no
# block sees another's files, DDS traffic or processes. Most wait on DDS and a simulated profile's
# seconds. test_command_block then checks each block's own result, as before.
BLOCKS_AT_ONCE = 2


@pytest.fixture(scope="module")
def block_runs(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """Every selected command block's (exit status, output), or the exception running it raised."""
    from concurrent.futures import ThreadPoolExecutor

    selected = [
        item.callspec.params["block"]
        for item in request.session.items
        if item.module is request.module and item.originalname == "test_command_block"
    ]

    folders = [tmp_path_factory.mktemp("block") for _ in selected]

    def run(block: Block, folder: Path) -> object:
        try:
            return run_block(block, folder)
        except BaseException as exc:  # pytest.skip too: the test raises it again
            return exc

    with ThreadPoolExecutor(BLOCKS_AT_ONCE) as pool:
        return dict(zip([b.where for b in selected], pool.map(run, selected, folders)))


@pytest.mark.skipif(not (VENV / "bin" / "rotor-monitor").exists(), reason="the docs' commands use .venv (setup.sh)")
@pytest.mark.timeout(3 * BLOCK_TIMEOUT_S + 60)  # the first one waits for the blocks run before it
@pytest.mark.parametrize(("block", "example"), RUNNABLE, ids=[b.where for b, _ in RUNNABLE])
def test_command_block(block: Block, example: Block | None, block_runs: dict[str, object]) -> None:
    """The block exits 0 and prints what the output example after it shows."""
    result = block_runs[block.where]
    if isinstance(result, BaseException):
        raise result
    status, output = result
    assert status == 0, f"{block.where}: exit status {status}\n--- block:\n{block.text}--- output:\n{output[-6000:]}"
    if example is not None:
        line = missing_output(example.text, output)
        assert line is None, (
            f"{block.where}: the output example at {example.where} shows\n  {line}\n"
            f"which is not in the output (in order):\n{output[-6000:]}"
        )


# --------------------------------------------------------------------------- blocks that need a test of their own


@pytest.mark.skipif(not (VENV / "bin" / "rotor-monitor").exists(), reason="scripts/test.sh uses .venv")
@pytest.mark.timeout(300)
def test_the_test_command_runs_ruff_and_pytest() -> None:
    """`bash scripts/test.sh` with pytest arguments, as the README says: set-up (a no-op on a ready
    venv), ruff, then pytest on what is named (here one fast test of this file), exit 0."""
    blocks_tested_by("test_the_test_command_runs_ruff_and_pytest")
    target = "test/test_docs.py::test_the_output_matcher_matches_and_fails"
    proc = subprocess.run(
        ["bash", "scripts/test.sh", target, "-q"], cwd=REPO, capture_output=True, text=True, timeout=280, check=False
    )
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, output[-4000:]
    assert "All checks passed!" in output  # ruff
    assert re.search(r"^1 passed", output, re.M), output[-4000:]


def test_the_benchmarks_in_the_docs_are_the_benchmarks_in_bench() -> None:
    """docs/performance.md's table has a row for every bench/bench_NAME.py and for nothing else, and
    every `bench/run NAME` shown names existing benchmarks."""
    benchmarks = {p.stem.removeprefix("bench_") for p in (REPO / "bench").glob("bench_*.py")}
    text = (REPO / "docs" / "performance.md").read_text()
    rows = set(re.findall(r"^\| `(\w+)`", text, re.M))
    assert rows == benchmarks, f"table rows {sorted(rows)}, bench/ has {sorted(benchmarks)}"
    for block in blocks_tested_by("test_the_benchmarks_in_the_docs_are_the_benchmarks_in_bench"):
        for line in block.text.splitlines():
            words = shlex.split(line, comments=True)
            if words:
                assert words[0] == "bench/run", f"{block.where}: {line}"
                assert set(words[1:]) <= benchmarks, f"{block.where}: {line}: no such benchmark"
    assert (REPO / "bench" / "run").is_file()


@pytest.mark.timeout(120)
def test_the_sros2_node_command_line_is_accepted(can_unshare: bool, tmp_path: Path) -> None:
    """The node's command line of the SROS2 example (namespace remap and --enclave) starts the node,
    which then stops cleanly on SIGINT. The keystore (`ros2 security`, not on PyPI) and DDS-Security
    cannot run here (the PyPI Fast DDS is built without the security plugins), so this runs without
    ROS_SECURITY_ENABLE, under the project's loopback-only DDS environment, not the example's SUBNET."""
    (block,) = blocks_tested_by("test_the_sros2_node_command_line_is_accepted")
    lines = [line for line in block.text.splitlines() if line.startswith("rotor-monitor run")]
    assert len(lines) == 1, block.text
    args = shlex.split(lines[0], comments=True)[1:]
    assert "--enclave" in args
    ns = RosNamespace(tmp_path / "ns")
    try:
        node = ns.start([sys.executable, "-c", CLI_CODE, *args], name="sros2_node", cwd=tmp_path)
        namespace = args[args.index("-r") + 1].removeprefix("__ns:=") if "-r" in args else ""
        node.wait_for(rf"monitoring \S+ on {re.escape(namespace)}/speed", 60)
        assert node.stop(signal.SIGINT, 30) == 0, node.tail()
    finally:
        ns.close()
