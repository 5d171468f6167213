"""The package layout: layers, no import cycles, modules of one concept, a self-contained repo.

Every module of pcontrol is imported, and its imports are read from its source (module
level and inside functions; ``if TYPE_CHECKING:`` blocks are type hints, not imports).
The layers, bottom to top (``docs/architecture.md``)::

    foundation    errors, validation, trajectory, kernels (compiled, imports nothing of pcontrol)
    model         distribution          (independent of each other)
    control       robots    identification      (independent of each other)
    simulation
    apps
    pcontrol (the public API), pcontrol.__main__

A module may import modules of its own subpackage and of lower layers only.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
from pathlib import Path

import pytest

import pcontrol

PACKAGE = Path(pcontrol.__file__).resolve().parent
ROOT = PACKAGE.parent

LAYERS = {
    "pcontrol._version": 0,
    "pcontrol.provenance": 0,
    "pcontrol.errors": 0,
    "pcontrol.validation": 0,
    "pcontrol.trajectory": 0,
    "pcontrol.kernels": 0,
    "pcontrol.model": 1,
    "pcontrol.distribution": 1,
    "pcontrol.control": 2,
    "pcontrol.robots": 2,
    "pcontrol.identification": 2,
    "pcontrol.simulation": 3,
    "pcontrol.apps": 4,
    "pcontrol": 5,
    "pcontrol.__main__": 5,
}
# the foundation modules, in the order they may import each other
FOUNDATION = (
    "pcontrol._version",
    "pcontrol.provenance",
    "pcontrol.errors",
    "pcontrol.validation",
    "pcontrol.trajectory",
)
MAX_LINES = 600
LONG_MODULES: dict[str, str] = {}  # module -> why it may be longer (none today)


def _modules() -> list[str]:
    names = ["pcontrol"]
    for info in pkgutil.walk_packages([str(PACKAGE)], prefix="pcontrol."):
        names.append(info.name)
    return sorted(names)


MODULES = _modules()


def _path(module: str) -> Path:
    parts = module.split(".")[1:]
    candidate = PACKAGE.joinpath(*parts)
    return candidate / "__init__.py" if candidate.is_dir() else candidate.with_suffix(".py")


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(module: str) -> set[str]:
    """The pcontrol modules ``module`` imports at run time (resolved, absolute)."""
    path = _path(module)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                for other in child.orelse:
                    visit(other)
                continue
            if isinstance(child, ast.Import):
                found.update(a.name for a in child.names if a.name.startswith("pcontrol"))
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[: len(base) - (child.level - 1)]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                if not target.startswith("pcontrol"):
                    continue
                submodules = [f"{target}.{a.name}" for a in child.names]
                named = [s for s in submodules if s in MODULES]
                found.update(named)
                if len(named) < len(submodules):
                    found.add(target)
            visit(child)

    visit(ast.parse(path.read_text()))
    found.discard(module)
    return found


GRAPH = {module: _imports(module) for module in MODULES}


def _layer(module: str) -> tuple[str, int]:
    for prefix in sorted(LAYERS, key=len, reverse=True):
        if module == prefix or module.startswith(prefix + "."):
            return prefix, LAYERS[prefix]
    raise AssertionError(f"{module} is in no layer: add it to LAYERS")


def test_the_graph_is_read():
    """The import reader sees what is there (a reader that saw nothing would pass all)."""
    assert len(MODULES) > 40
    assert "pcontrol.model.state" in GRAPH["pcontrol.model.robot"]
    assert "pcontrol.model.assembly" in GRAPH["pcontrol.model.robot"]  # `from . import`
    assert "pcontrol.model.robot" not in GRAPH["pcontrol.model.state"]  # TYPE_CHECKING only
    assert "pcontrol.model" in GRAPH["pcontrol.control.base"]
    assert "pcontrol.apps.paper" in GRAPH["pcontrol.apps.cli"]  # inside a function


@pytest.mark.parametrize("module", MODULES)
def test_every_module_imports(module):
    if module.endswith(".__main__"):
        pytest.skip("runs a command line; covered by tests/apps/test_cli.py")
    importlib.import_module(module)


@pytest.mark.parametrize("module", MODULES)
def test_imports_go_down_the_layers(module):
    own, rank = _layer(module)
    if own in FOUNDATION:
        allowed = set(FOUNDATION[: FOUNDATION.index(own)])
        assert GRAPH[module] <= allowed, f"{module} imports {GRAPH[module] - allowed}"
        return
    for target in sorted(GRAPH[module]):
        other, other_rank = _layer(target)
        if other == own:
            continue
        assert other_rank < rank, (
            f"{module} (layer {own}, {rank}) imports {target} (layer {other}, {other_rank})"
        )


def test_no_import_cycle():
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(module: str) -> None:
        state[module] = 1
        stack.append(module)
        for target in sorted(GRAPH.get(module, ())):
            if state.get(target) == 1:
                cycle = [*stack[stack.index(target) :], target]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if target not in state:
                visit(target)
        stack.pop()
        state[module] = 2

    for module in MODULES:
        if module not in state:
            visit(module)


@pytest.mark.parametrize("module", MODULES)
def test_modules_are_short(module):
    lines = len(_path(module).read_text().splitlines())
    limit = MAX_LINES if module not in LONG_MODULES else 10 * MAX_LINES
    assert lines <= limit, f"{module}: {lines} lines > {MAX_LINES} (one concept per module)"


@pytest.mark.parametrize(
    "package", [m for m in MODULES if _path(m).name == "__init__.py" and m != "pcontrol"]
)
def test_subpackages_say_what_they_hold_and_may_import(package):
    doc = importlib.import_module(package).__doc__ or ""
    assert "import" in doc, f"{package}'s docstring must say what it may import"


def test_the_repository_points_nowhere_outside():
    """No tracked file sends readers to material outside the repository."""
    outside = ".." + "/shared"
    try:
        files = subprocess.run(
            ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    offenders = []
    for name in files:
        path = ROOT / name
        if path.suffix not in (".py", ".md", ".toml", ".cff", ".urdf", ".xml", ".txt", ""):
            continue
        if path.is_file() and (outside in path.read_text(errors="ignore")):
            offenders.append(name)
    assert not offenders, f"files pointing outside the repository: {offenders}"
