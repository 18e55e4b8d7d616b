"""The package's layers: every module imports on its own, no import cycle, data flows one way.

``model → optimization → generation → library`` for gaits, and the file format
(``gaitlib.library``) never reaches back up into the optimizer or the build. The import graph is
read from the source (every ``import`` statement, also those inside functions and
``TYPE_CHECKING`` blocks), so a lazy import cannot hide a cycle or a layer violation.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "gaitlib"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str) -> set[str]:
    """The gaitlib modules ``name`` imports anywhere in its source (its own package excluded)."""
    path = MODULES[name]
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in MODULES)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                module = ".".join([*base, node.module] if node.module else base)
            else:
                module = node.module or ""
            for alias in node.names:
                submodule = f"{module}.{alias.name}"
                if submodule in MODULES:
                    found.add(submodule)
                elif module in MODULES:
                    found.add(module)
    found.discard(name)
    return found


GRAPH = {name: _imports(name) for name in MODULES}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def _in(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def test_the_cycle_finder_finds_a_cycle():
    """The check below can fail: a three-module ring is reported as one cycle."""
    ring = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(ring) == [["a", "b", "c"]]


def test_no_gaitlib_module_imports_itself_back_through_others():
    """No import cycle anywhere in gaitlib, lazy and type-only imports included."""
    assert _cycles(GRAPH) == []


@pytest.mark.parametrize(
    ("layer", "forbidden"),
    [
        ("gaitlib.library", ("gaitlib.optimization", "gaitlib.generation")),
        ("gaitlib.optimization", ("gaitlib.library", "gaitlib.generation")),
        ("gaitlib.verification", ("gaitlib.optimization", "gaitlib.generation", "gaitlib.library")),
    ],
)
def test_a_lower_layer_never_imports_a_higher_one(layer, forbidden):
    """The file format and the optimizer import neither each other nor the build stage."""
    violations = sorted(
        (name, target)
        for name, targets in GRAPH.items()
        if _in(name, layer)
        for target in targets
        if any(_in(target, f) for f in forbidden)
    )
    assert violations == []


LAYER_IMPORT = """
import importlib, sys
for name in sys.argv[2:]:
    importlib.import_module(name)
forbidden = sys.argv[1].split(",")
loaded = [m for m in sys.modules if any(m == f or m.startswith(f + ".") for f in forbidden)]
assert not loaded, loaded
"""


@pytest.mark.parametrize(
    ("layer", "forbidden"),
    [
        ("gaitlib.library", ("gaitlib.optimization", "gaitlib.generation")),
        ("gaitlib.optimization", ("gaitlib.library", "gaitlib.generation")),
    ],
)
def test_importing_a_layer_loads_no_higher_layer(layer, forbidden):
    """In a fresh interpreter, importing every module of the layer leaves the others unloaded."""
    names = [name for name in MODULES if _in(name, layer)]
    code = [sys.executable, "-c", LAYER_IMPORT, ",".join(forbidden), *names]
    subprocess.run(code, check=True, cwd=ROOT)


FORK_EACH = """
import importlib, os, sys, traceback
names = sys.argv[1:]
# The third-party modules gaitlib uses are loaded once (their names found by a child that imports
# all of gaitlib); each gaitlib module is then imported in a forked child that has no gaitlib
# module loaded yet, as in a fresh interpreter.
read, write = os.pipe()
if os.fork() == 0:
    for name in names:
        importlib.import_module(name)
    others = [m for m in list(sys.modules) if m.split(".")[0] != "gaitlib"]
    with os.fdopen(write, "w") as out:
        out.write("\\n".join(others))
    os._exit(0)
os.close(write)
with os.fdopen(read) as inp:
    third_party = inp.read().split()
os.wait()
for module in third_party:
    try:
        importlib.import_module(module)
    except BaseException:
        pass
assert not [m for m in sys.modules if m.split(".")[0] == "gaitlib"]
failed = []
for name in names:
    pid = os.fork()
    if pid == 0:
        try:
            importlib.import_module(name)
        except BaseException:
            traceback.print_exc()
            os._exit(1)
        os._exit(0)
    if os.waitpid(pid, 0)[1] != 0:
        failed.append(name)
assert not failed, failed
"""


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs os.fork")
def test_every_gaitlib_module_imports_first_on_its_own():
    """Each module imports when it is the first gaitlib module loaded (no order dependence)."""
    subprocess.run([sys.executable, "-c", FORK_EACH, *MODULES], check=True, cwd=ROOT)
