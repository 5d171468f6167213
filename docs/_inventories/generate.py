"""Write the intersphinx inventories of the projects that pcontrol's documentation links to.

Python, numpy, scipy, Pinocchio, qpsolvers, lxml and matplotlib.

The documentation is built without network access (CI and the development machines reach
only package registries), so Sphinx cannot download the projects' ``objects.inv``. This
script writes stand-ins from the *installed* packages' public names and the projects' real
URL patterns, in Sphinx's inventory format (version 2), and checks that each file loads
with :class:`sphinx.util.inventory.InventoryFile`. ``docs/conf.py`` points intersphinx at
the files written here; the build never tries the network.

Regenerate after upgrading one of these packages (the output is deterministic)::

    python docs/_inventories/generate.py

Pinocchio publishes Doxygen (C++) pages, not a Sphinx inventory: its classes point to
their Doxygen struct page where pcontrol uses them, every other name to the page of the
``pinocchio`` namespace, which lists them all.
"""

from __future__ import annotations

import builtins
import importlib
import inspect
import sys
import zlib
from collections.abc import Iterable
from pathlib import Path

from sphinx.util.inventory import InventoryFile

HERE = Path(__file__).resolve().parent

PYTHON_URL = "https://docs.python.org/3/"
NUMPY_URL = "https://numpy.org/doc/stable/"
SCIPY_URL = "https://docs.scipy.org/doc/scipy/"
PINOCCHIO_URL = "https://gepettoweb.laas.fr/doc/stack-of-tasks/pinocchio/master/doxygen-html/"
QPSOLVERS_URL = "https://qpsolvers.github.io/qpsolvers/"
LXML_URL = "https://lxml.de/apidoc/"
MATPLOTLIB_URL = "https://matplotlib.org/stable/api/"

Entry = tuple[str, str, str]  # (name, "domain:role", location relative to the URL)


def _public(module) -> list[str]:
    names = set(getattr(module, "__all__", ()))
    if inspect.ismodule(module) and module.__name__ in _STDLIB:  # __all__ can be partial
        names |= {n for n in dir(module) if not n.startswith("_") and not n[0].islower()}
    if not names:
        names = {n for n in dir(module) if not n.startswith("_")}
    return sorted(n for n in names if isinstance(n, str) and hasattr(module, n))


def _role(obj) -> str:
    if inspect.ismodule(obj):
        return "py:module"
    if inspect.isclass(obj):
        return "py:exception" if issubclass(obj, BaseException) else "py:class"
    if callable(obj):
        return "py:function"
    return "py:data"


def write(path: Path, project: str, version: str, entries: Iterable[Entry]) -> int:
    """Write one inventory; returns the number of entries (checked by loading it back)."""
    unique = {(name, role): location for name, role, location in entries}
    lines = [f"{name} {role} 1 {location} -" for (name, role), location in sorted(unique.items())]
    header = (
        "# Sphinx inventory version 2\n"
        f"# Project: {project}\n"
        f"# Version: {version}\n"
        "# The remainder of this file is compressed using zlib.\n"
    ).encode()
    body = zlib.compress(("\n".join(lines) + "\n").encode(), 9)
    path.write_bytes(header + body)
    loaded = InventoryFile.loads(path.read_bytes(), uri="")
    count = sum(len(v) for v in loaded.data.values())
    if count != len(lines):
        raise RuntimeError(f"{path}: wrote {len(lines)} entries, read back {count}")
    return count


# ---------------------------------------------------------------------------- Python

_FUNCTIONS_PAGE = {
    "bool", "bytearray", "complex", "float", "frozenset", "int", "memoryview", "object",
    "property", "slice", "staticmethod", "classmethod", "super", "type", "zip", "enumerate",
    "filter", "map", "reversed",
}  # fmt: skip
_STDTYPES_PAGE = {"bytes", "dict", "list", "range", "set", "str", "tuple"}
_STDLIB = (
    "abc", "argparse", "collections", "collections.abc", "concurrent.futures", "contextlib",
    "csv", "dataclasses", "enum", "functools", "io", "itertools", "json", "math", "os",
    "os.path", "pathlib", "platform", "subprocess", "tempfile", "time", "typing", "warnings",
    "zipfile",
)  # fmt: skip


def python_entries() -> list[Entry]:
    """Python's builtins and the standard-library modules pcontrol's docs meet."""
    out: list[Entry] = [("None", "py:data", "library/constants.html#None")]
    out += [(n, "py:data", f"library/constants.html#{n}") for n in ("True", "False", "Ellipsis")]
    for name in dir(builtins):
        if name.startswith("_"):
            continue
        obj = getattr(builtins, name)
        if inspect.isclass(obj) and issubclass(obj, BaseException):
            out.append((name, "py:exception", f"library/exceptions.html#{name}"))
        elif name in _STDTYPES_PAGE:
            out.append((name, "py:class", f"library/stdtypes.html#{name}"))
        elif inspect.isclass(obj):
            out.append((name, "py:class", f"library/functions.html#{name}"))
        elif callable(obj):
            out.append((name, "py:function", f"library/functions.html#{name}"))
    for modname in _STDLIB:
        module = importlib.import_module(modname)
        page = f"library/{modname}.html"
        out.append((modname, "py:module", f"{page}#module-{modname}"))
        for name in _public(module):
            obj = getattr(module, name)
            if inspect.ismodule(obj):
                continue
            full = f"{modname}.{name}"
            out.append((full, _role(obj), f"{page}#{full}"))
            if modname == "typing":  # special forms: Python's inventory has them as data
                out.append((full, "py:data", f"{page}#{full}"))
            if inspect.isclass(obj):
                for attr, value in vars(obj).items():
                    if not attr.startswith("_") and callable(value):
                        out.append((f"{full}.{attr}", "py:method", f"{page}#{full}.{attr}"))
    return out


# ---------------------------------------------------------------------------- numpy

_NUMPY_MODULES = {
    "numpy": "reference/index.html",
    "numpy.linalg": "reference/routines.linalg.html",
    "numpy.random": "reference/random/index.html",
    "numpy.typing": "reference/typing.html",
}


def numpy_entries() -> list[Entry]:
    """numpy's top level, ``ndarray``, ``linalg``, ``random`` and ``typing``."""
    import numpy as np

    out: list[Entry] = []
    for modname, page in _NUMPY_MODULES.items():
        out.append((modname, "py:module", f"{page}#module-{modname}"))
    for name in _public(np):
        obj = getattr(np, name)
        if inspect.ismodule(obj):
            continue
        full = f"numpy.{name}"
        if inspect.isclass(obj) and issubclass(obj, np.generic):
            out.append((full, "py:class", f"reference/arrays.scalars.html#{full}"))
        else:
            out.append((full, _role(obj), f"reference/generated/{full}.html#{full}"))
    for attr in _public(np.ndarray):
        full = f"numpy.ndarray.{attr}"
        role = "py:method" if callable(getattr(np.ndarray, attr)) else "py:attribute"
        out.append((full, role, f"reference/generated/{full}.html#{full}"))
    for name in _public(np.linalg):
        full = f"numpy.linalg.{name}"
        obj = getattr(np.linalg, name)
        if not inspect.ismodule(obj):
            out.append((full, _role(obj), f"reference/generated/{full}.html#{full}"))
    for name in ("Generator", "default_rng"):
        full = f"numpy.random.{name}"
        role = "py:class" if name == "Generator" else "py:function"
        out.append((full, role, f"reference/random/generator.html#{full}"))
    for name in _public(np.random.Generator):
        full = f"numpy.random.Generator.{name}"
        out.append((full, "py:method", f"reference/random/generated/{full}.html#{full}"))
    for name in _public(np.random):
        full = f"numpy.random.{name}"
        obj = getattr(np.random, name)
        if name not in ("Generator", "default_rng") and not inspect.ismodule(obj):
            out.append((full, _role(obj), f"reference/random/generated/{full}.html#{full}"))
    import numpy.typing as npt

    for name in _public(npt):
        full = f"numpy.typing.{name}"
        out.append((full, "py:data", f"reference/typing.html#{full}"))
    return out


# ---------------------------------------------------------------------------- scipy

_SCIPY_MODULES = (
    "scipy.integrate",
    "scipy.interpolate",
    "scipy.linalg",
    "scipy.optimize",
    "scipy.sparse",
    "scipy.spatial",
    "scipy.spatial.transform",
)


def scipy_entries() -> list[Entry]:
    """The scipy subpackages pcontrol uses, their functions, classes and methods."""
    out: list[Entry] = [("scipy", "py:module", "reference/index.html#module-scipy")]
    for modname in _SCIPY_MODULES:
        module = importlib.import_module(modname)
        page = "reference/" + modname.removeprefix("scipy.") + ".html"
        out.append((modname, "py:module", f"{page}#module-{modname}"))
        for name in _public(module):
            obj = getattr(module, name)
            if inspect.ismodule(obj):
                continue
            full = f"{modname}.{name}"
            out.append((full, _role(obj), f"reference/generated/{full}.html#{full}"))
            if inspect.isclass(obj):
                for attr in _public(obj):
                    if callable(getattr(obj, attr, None)):
                        f = f"{full}.{attr}"
                        out.append((f, "py:method", f"reference/generated/{f}.html#{f}"))
    return out


# ---------------------------------------------------------------------------- Pinocchio

_PINOCCHIO_STRUCTS = {
    "Model": "structpinocchio_1_1ModelTpl.html",
    "Data": "structpinocchio_1_1DataTpl.html",
    "SE3": "structpinocchio_1_1SE3Tpl.html",
    "Frame": "structpinocchio_1_1FrameTpl.html",
    "Inertia": "structpinocchio_1_1InertiaTpl.html",
    "RigidConstraintModel": "structpinocchio_1_1RigidConstraintModelTpl.html",
    "RigidConstraintData": "structpinocchio_1_1RigidConstraintDataTpl.html",
}


def pinocchio_entries() -> list[Entry]:
    """Every public name of ``pinocchio`` (Doxygen pages: see the module docstring)."""
    import pinocchio as pin

    namespace = "namespacepinocchio.html"
    out: list[Entry] = [("pinocchio", "py:module", "index.html")]
    for name in _public(pin):
        obj = getattr(pin, name)
        if inspect.ismodule(obj):
            continue
        location = _PINOCCHIO_STRUCTS.get(name, namespace)
        role = _role(obj)
        out.append((f"pinocchio.{name}", role, location))
        module = getattr(obj, "__module__", None)
        if inspect.isclass(obj) and module and module.startswith("pinocchio."):
            out.append((f"{module}.{name}", role, location))  # as type hints spell them
    return out


# ---------------------------------------------------------------------------- qpsolvers

_QPSOLVERS_PAGES = {
    "solve_qp": "quadratic-programming.html",
    "solve_problem": "quadratic-programming.html",
    "Problem": "quadratic-programming.html",
    "Solution": "quadratic-programming.html",
    "solve_ls": "least-squares.html",
    "available_solvers": "supported-solvers.html",
    "dense_solvers": "supported-solvers.html",
    "sparse_solvers": "supported-solvers.html",
}


def qpsolvers_entries() -> list[Entry]:
    """qpsolvers' solve functions, problem and solution classes, solver modules."""
    import qpsolvers

    out: list[Entry] = [("qpsolvers", "py:module", "index.html#module-qpsolvers")]
    for name in _public(qpsolvers):
        obj = getattr(qpsolvers, name)
        if inspect.ismodule(obj):
            continue
        page = _QPSOLVERS_PAGES.get(name, "developer-notes.html")
        out.append((f"qpsolvers.{name}", _role(obj), f"{page}#qpsolvers.{name}"))
    # qpsolvers documents its classes under their defining modules
    for full in ("qpsolvers.problem.Problem", "qpsolvers.solution.Solution"):
        out.append((full, "py:class", f"quadratic-programming.html#{full}"))
    for solver in qpsolvers.available_solvers:
        mod = f"qpsolvers.solvers.{solver}_"
        out.append((mod, "py:module", f"supported-solvers.html#module-{mod}"))
    return out


# ---------------------------------------------------------------------------- lxml


def lxml_entries() -> list[Entry]:
    """``lxml.etree`` (its API pages are Sphinx-generated per module)."""
    import lxml.etree

    page = "lxml.etree.html"
    out: list[Entry] = [("lxml.etree", "py:module", f"{page}#module-lxml.etree")]
    for name in dir(lxml.etree):
        if name.startswith("__"):
            continue
        obj = getattr(lxml.etree, name)
        if inspect.ismodule(obj):
            continue
        out.append((f"lxml.etree.{name}", _role(obj), f"{page}#lxml.etree.{name}"))
    return out


# ---------------------------------------------------------------------------- matplotlib

_MATPLOTLIB_MODULES = {
    "matplotlib.figure": "figure_api.html",
    "matplotlib.axes": "axes_api.html",
    "matplotlib.pyplot": "pyplot_summary.html",
    "matplotlib.animation": "animation_api.html",
}


def matplotlib_entries() -> list[Entry]:
    """The figure, axes, pyplot and animation modules (one generated page per name)."""
    out: list[Entry] = [("matplotlib", "py:module", "matplotlib_configuration_api.html")]
    for modname, page in _MATPLOTLIB_MODULES.items():
        module = importlib.import_module(modname)
        out.append((modname, "py:module", f"{page}#module-{modname}"))
        for name in _public(module):
            obj = getattr(module, name)
            if inspect.ismodule(obj) or getattr(obj, "__module__", modname) != modname:
                continue
            full = f"{modname}.{name}"
            out.append((full, _role(obj), f"_as_gen/{full}.html#{full}"))
    return out


def _version(name: str) -> str:
    from importlib.metadata import version

    return version(name)


def main() -> None:
    """Write every inventory next to this script."""
    written = {
        "python.inv": write(
            HERE / "python.inv",
            "Python",
            f"{sys.version_info.major}.{sys.version_info.minor}",
            python_entries(),
        ),
        "numpy.inv": write(HERE / "numpy.inv", "NumPy", _version("numpy"), numpy_entries()),
        "scipy.inv": write(HERE / "scipy.inv", "SciPy", _version("scipy"), scipy_entries()),
        "pinocchio.inv": write(
            HERE / "pinocchio.inv", "pinocchio", _version("pin"), pinocchio_entries()
        ),
        "qpsolvers.inv": write(
            HERE / "qpsolvers.inv", "qpsolvers", _version("qpsolvers"), qpsolvers_entries()
        ),
        "lxml.inv": write(HERE / "lxml.inv", "lxml", _version("lxml"), lxml_entries()),
        "matplotlib.inv": write(
            HERE / "matplotlib.inv", "Matplotlib", _version("matplotlib"), matplotlib_entries()
        ),
    }
    for name, count in written.items():
        print(f"{name}: {count} entries")


if __name__ == "__main__":
    main()
