"""The security claims of the README, checked in the code (AST of every module of the package).

- No code is executed from configs or bags: no eval/exec/compile, no pickle/marshal/shelve, and
  every YAML load is a safe one (yaml.safe_load or a SafeLoader subclass).
- No network beyond DDS: no socket, http, urllib, ftplib, smtplib, xmlrpc; subprocess only in the
  demo (which starts the node and the simulator by argument list, never through a shell) and in the
  engine's lookahead (which starts ``python -m rotor_monitor.engine.lookahead``, talking over its pipes).
- Dynamic imports only of names built from constants or of ``<pkg>.msg`` message modules.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "rotor_monitor"
SOURCES = sorted(PACKAGE.rglob("*.py"))

FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__", "breakpoint"}
FORBIDDEN_MODULES = {
    "pickle", "cPickle", "dill", "marshal", "shelve", "jsonpickle", "socket", "socketserver", "ssl", "http",
    "urllib", "urllib3", "requests", "ftplib", "smtplib", "telnetlib", "xmlrpc", "subprocess", "multiprocessing",
    "webbrowser", "ctypes",
}  # fmt: skip
UNSAFE_YAML = {"load", "load_all", "full_load", "full_load_all", "unsafe_load", "unsafe_load_all"}
SAFE_LOADERS = {"SafeLoader", "CSafeLoader"}
SUBPROCESS_OK = {
    "demo.py",  # starts rotor-monitor run / simulate and unshare, argument lists only
    "engine/lookahead.py",  # starts its own worker module with sys.executable, stdin/stdout pipes only
}
DYNAMIC_IMPORT_OK = {
    ("cli/__init__.py", "rotor_monitor.cli."),  # a module of the COMMANDS tuple
    ("ros/msgdict.py", ".msg"),  # <pkg>.msg of a message type name
    ("cli/record.py", ""),  # <pkg>.<msg|srv> of a discovered message type (see the README)
}


def _modules() -> list[tuple[str, ast.Module]]:
    return [(str(p.relative_to(PACKAGE)), ast.parse(p.read_text(), str(p))) for p in SOURCES]


def test_the_scan_sees_the_package() -> None:
    names = {name for name, _ in _modules()}
    assert {"config.py", "engine/engine.py", "recording/repair.py", "ros/node.py"} <= names


@pytest.mark.parametrize(("name", "tree"), _modules(), ids=[str(p.relative_to(PACKAGE)) for p in SOURCES])
def test_no_code_execution_or_network(name: str, tree: ast.Module) -> None:
    problems = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            for mod in mods:
                if mod.split(".")[0] in FORBIDDEN_MODULES and not (mod == "subprocess" and name in SUBPROCESS_OK):
                    problems.append(f"line {node.lineno}: imports {mod}")
        elif isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Name) and func.id in FORBIDDEN_CALLS:
                constant = func.id == "__import__" and all(isinstance(a, ast.Constant) for a in node.args)
                if not constant:
                    problems.append(f"line {node.lineno}: calls {func.id}()")
            for keyword in node.keywords:
                if keyword.arg == "shell" and not (isinstance(keyword.value, ast.Constant) and not keyword.value.value):
                    problems.append(f"line {node.lineno}: shell=True")
            if isinstance(func, ast.Attribute) and func.attr in UNSAFE_YAML:
                owner = func.value.id if isinstance(func.value, ast.Name) else ""
                if owner == "yaml":
                    loader = next((k.value for k in node.keywords if k.arg == "Loader"), None)
                    safe = isinstance(loader, ast.Name) and loader.id in SAFE_LOADERS | {"SafeLoader"}
                    safe |= isinstance(loader, ast.Attribute) and loader.attr in SAFE_LOADERS
                    if not safe:
                        problems.append(f"line {node.lineno}: yaml.{func.attr} without a safe loader")
            spawn = {"system", "popen", "execv", "execvp", "spawnv"}
            if isinstance(func, ast.Attribute) and func.attr in spawn and ast.unparse(func.value) == "os":
                problems.append(f"line {node.lineno}: os.{func.attr}")
            if isinstance(func, ast.Attribute) and func.attr == "import_module":
                first = node.args[0] if node.args else None
                prefix = ""
                if isinstance(first, ast.JoinedStr):
                    prefix = "".join(v.value for v in first.values if isinstance(v, ast.Constant))
                if not any(name == f and p in prefix for f, p in DYNAMIC_IMPORT_OK):
                    problems.append(f"line {node.lineno}: dynamic import {ast.unparse(node)}")
    assert not problems, f"{name}: " + "; ".join(problems)


def test_safe_loader_constructs_no_python_objects() -> None:
    """The project's SafeLoader knows no python/* tag (it is a yaml.SafeLoader subclass)."""
    import yaml

    from rotor_monitor.config import SafeLoader

    assert issubclass(SafeLoader, yaml.SafeLoader)
    tags = set(SafeLoader.yaml_constructors) | set(SafeLoader.yaml_multi_constructors)
    assert not [t for t in tags if t and "python" in t]


def test_every_yaml_load_in_the_package_is_safe() -> None:
    """Belt and braces over the AST check: the text never mentions an unsafe loader."""
    for path in SOURCES:
        text = path.read_text()
        for bad in ("yaml.Loader", "UnsafeLoader", "FullLoader", "unsafe_load", "full_load"):
            assert bad not in text, f"{path}: {bad}"
