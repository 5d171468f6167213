"""pcontrol's API reference as reStructuredText, generated from the code (no Sphinx needed).

One page per name of ``pcontrol.__all__`` (its canonical documentation: ``pcontrol.NAME``)
and one per module of every subpackage (its docstring, the objects it defines that are not
top-level public, links to those that are), and a front page listing them by topic. A
symbol added to ``__all__`` or a new module therefore appears without editing the docs.
``docs/_ext/pcontrol_docs.py`` calls :func:`write_api` at each build;
``tests/test_docs.py`` checks the output covers ``pcontrol.__all__``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path
from typing import Any

__all__ = [
    "GROUPS",
    "api_index",
    "canonical_names",
    "data_module",
    "escape_bars",
    "module_page",
    "modules",
    "public_symbols",
    "resolve_object",
    "summary",
    "symbol_page",
    "write_api",
]

#: Titles of the groups of the top-level reference, by the subpackage defining each name.
GROUPS = {
    "pcontrol.model": "Robots, states, kinematics and dynamics",
    "pcontrol.trajectory": "References (trajectories)",
    "pcontrol.control": "Controllers and inverse dynamics",
    "pcontrol.distribution": "Torque redistribution",
    "pcontrol.robots": "Bundled robots",
    "pcontrol.simulation": "Simulation",
    "pcontrol.identification": "Identification",
    "pcontrol.errors": "Errors and warnings",
}
OTHER_GROUP = "Other"


# ---------------------------------------------------------------------- what is public


def modules(package: str = "pcontrol") -> list[str]:
    """Every module of the package (``__main__`` modules excluded: importing them runs them)."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, f"{package}."):
        if info.name.rsplit(".", 1)[-1] != "__main__":
            names.append(info.name)
    return sorted(names)


def _is_kernel(obj: Any) -> bool:
    """A compiled kernel: a numba dispatcher, documented as the Python function it wraps."""
    return callable(obj) and inspect.isfunction(getattr(obj, "py_func", None))


def _kind(obj: Any) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or _is_kernel(obj):
        return "function"
    return "data"


def _group(obj: Any, name: str) -> str:
    module = getattr(obj, "__module__", None) if _kind(obj) != "data" else None
    if module is None:
        module = data_module(name) or "pcontrol"
    for prefix, title in GROUPS.items():
        if module == prefix or module.startswith(prefix + "."):
            return title
    return OTHER_GROUP


def data_module(name: str) -> str | None:
    """The module defining a data name of ``pcontrol`` (the deepest that lists it)."""
    import pcontrol

    value = getattr(pcontrol, name)
    best = None
    for modname in modules():
        module = importlib.import_module(modname)
        listed = name in getattr(module, "__all__", ()) and getattr(module, name, None) is value
        if listed and (best is None or modname.count(".") > best.count(".")):
            best = modname
    return best


def public_symbols() -> list[tuple[str, Any]]:
    """(name, object) of ``pcontrol.__all__``, in its order."""
    import pcontrol

    return [(name, getattr(pcontrol, name)) for name in pcontrol.__all__]


def _defined_here(module, name: str) -> bool:
    obj = getattr(module, name)
    if _kind(obj) == "data":
        # data has no __module__: a package re-exports it, a module defines it
        return not hasattr(module, "__path__")
    return getattr(obj, "__module__", None) == module.__name__


def canonical_names() -> dict[str, str]:
    """Every public dotted name -> the name it is documented under."""
    import pcontrol

    top = {id(obj): f"pcontrol.{name}" for name, obj in public_symbols() if _kind(obj) != "data"}
    out: dict[str, str] = {f"pcontrol.{name}": f"pcontrol.{name}" for name in pcontrol.__all__}
    by_id: dict[int, str] = dict(top)
    for modname in modules():
        module = importlib.import_module(modname)
        for name in getattr(module, "__all__", ()):
            if not hasattr(module, name):
                continue
            obj = getattr(module, name)
            full = f"{modname}.{name}"
            if _kind(obj) != "data" and id(obj) in top:
                out[full] = top[id(obj)]
            elif _defined_here(module, name):
                out[full] = full
                if _kind(obj) != "data":
                    by_id.setdefault(id(obj), full)
    for modname in modules():
        module = importlib.import_module(modname)
        for name in getattr(module, "__all__", ()):
            full = f"{modname}.{name}"
            if full in out or not hasattr(module, name):
                continue
            obj = getattr(module, name)
            if _kind(obj) != "data" and id(obj) in by_id:
                out[full] = by_id[id(obj)]
    for modname in modules():
        module = importlib.import_module(modname)
        for name in getattr(module, "__all__", ()):
            full = f"{modname}.{name}"
            if full not in out and _kind(getattr(module, name, None)) == "data":
                value = getattr(module, name)
                for other, target in out.items():
                    oname = other.rsplit(".", 1)
                    if oname[1] == name and target == other:
                        omod = importlib.import_module(oname[0])
                        if getattr(omod, name, None) is value:
                            out[full] = target
                            break
    return out


# ---------------------------------------------------------------------- the API pages


def _title(text: str, char: str = "=") -> list[str]:
    return [text, char * len(text), ""]


def _directive(kind: str, target: str, obj: Any = None) -> list[str]:
    if kind == "data":
        return [f".. autodata:: {target}", ""]
    if kind == "function":
        return [f".. autofunction:: {target}", ""]
    lines = [f".. auto{kind}:: {target}", "   :members:", "   :show-inheritance:"]
    if _private_base(obj):  # e.g. Robot's properties live in its base RobotDescription
        lines.append("   :inherited-members: object")
    return [*lines, ""]


def _private_base(cls: Any) -> bool:
    """Whether a class inherits from a pcontrol class documented nowhere at the top level."""
    if not inspect.isclass(cls) or issubclass(cls, BaseException):
        return False
    import pcontrol

    public = {id(getattr(pcontrol, name)) for name in pcontrol.__all__}
    return any(
        base.__module__.startswith("pcontrol.") and id(base) not in public
        for base in cls.__mro__[1:]
        if not getattr(base, "_is_protocol", False)
    )


def symbol_page(name: str, obj: Any) -> str:
    """The page of ``pcontrol.<name>``."""
    lines = [f".. _api-{name}:", "", *_title(f"pcontrol.{name}")]
    module = getattr(obj, "__module__", None) if _kind(obj) != "data" else data_module(name)
    if module and module != "pcontrol":
        lines += [f"Defined in :mod:`{module}`.", ""]
    lines += [".. currentmodule:: pcontrol", "", *_directive(_kind(obj), name, obj)]
    return "\n".join(lines)


def module_page(modname: str, canonical: dict[str, str]) -> str:
    """The page of one module: its docstring, what it defines, links to what it re-exports."""
    module = importlib.import_module(modname)
    lines = [*_title(f"``{modname}``"), f".. automodule:: {modname}", "   :no-members:", ""]
    documented, links = [], []
    for name in getattr(module, "__all__", ()):
        if not hasattr(module, name):
            continue
        full = f"{modname}.{name}"
        target = canonical.get(full, full)
        if target == full and modname != "pcontrol":  # pcontrol's own: the symbol pages
            documented.append((name, getattr(module, name)))
        else:
            links.append((name, target, getattr(module, name)))
    if links:
        lines += ["Public names documented elsewhere:", ""]
        for name, target, obj in links:
            role = {"function": "func", "data": "data", "exception": "exc"}.get(_kind(obj), "class")
            lines.append(f"* :py:{role}:`{name} <{target}>`")
        lines.append("")
    for name, obj in documented:
        lines += _directive(_kind(obj), full_name(modname, name), obj)
    return "\n".join(lines)


def full_name(modname: str, name: str) -> str:
    """``modname.name``."""
    return f"{modname}.{name}"


_ROLE = re.compile(r":(?:[\w-]+:)*[\w-]+:`~?(?:[^`<]*<)?([^`>]*)>?`")


def summary(obj: Any) -> str:
    """The first sentence of an object's docstring as plain reStructuredText.

    Roles become literals (a cross-reference in a summary table has no context to be
    resolved in), and ``|`` is escaped.
    """
    doc = inspect.getdoc(obj) or ""
    first = doc.split("\n\n", 1)[0].replace("\n", " ").strip()
    first = _ROLE.sub(lambda m: f"``{m.group(1).rsplit('.', 1)[-1]}``", first)
    first = re.sub(r"\$([^$]+)\$", r":math:`\1`", first)
    return escape_bars(first)


def _table(rows: list[tuple[str, str]]) -> list[str]:
    lines = [".. list-table::", "   :widths: 30 70", ""]
    for link, text in rows:
        lines += [f"   * - {link}", f"     - {text or ' '}"]
    lines.append("")
    return lines


def api_index(symbols: list[tuple[str, Any]], module_names: list[str]) -> str:
    """The reference's front page: every public symbol by group, then every module."""
    lines = [
        ".. _api:",
        "",
        *_title("API reference"),
        "Everything a user needs is importable from ``pcontrol`` (``pcontrol.__all__``,",
        "below by topic); the subpackages are where the code lives, one module per concept",
        "(:doc:`../architecture`). Units are SI; array shapes are given as (rows, columns)",
        "with the robot's dimensions n, k, m, n_a, r (:doc:`../formulation`).",
        "",
    ]
    groups: dict[str, list[tuple[str, Any]]] = {}
    for name, obj in symbols:
        groups.setdefault(_group(obj, name), []).append((name, obj))
    order = [*GROUPS.values(), OTHER_GROUP]
    for title in sorted(groups, key=order.index):
        rows = [
            (f":doc:`pcontrol.{name} <generated/pcontrol.{name}>`", summary(obj))
            for name, obj in groups[title]
        ]
        lines += [*_title(title, "-"), *_table(rows)]
    rows = []
    for modname in module_names:
        module = importlib.import_module(modname)
        rows.append((f":doc:`{modname} <modules/{modname}>`", summary(module)))
    lines += [*_title("Modules", "-"), *_table(rows)]
    lines += ["", ".. toctree::", "   :hidden:", ""]
    lines += [f"   generated/pcontrol.{name}" for name, _ in symbols]
    lines += [f"   modules/{m}" for m in module_names]
    lines.append("")
    return "\n".join(lines)


def write_api(out: Path) -> dict[str, str]:
    """Write the API sources into ``out``; returns {relative path: text} of what was written."""
    symbols = public_symbols()
    module_names = modules()
    canonical = canonical_names()
    pages = {"index.rst": api_index(symbols, module_names)}
    for name, obj in symbols:
        pages[f"generated/pcontrol.{name}.rst"] = symbol_page(name, obj)
    for modname in module_names:
        pages[f"modules/{modname}.rst"] = module_page(modname, canonical)
    for rel, text in pages.items():
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:  # keep mtimes: no needless rebuild
            path.write_text(text)
    wanted = {str(out / rel) for rel in pages}
    for path in out.rglob("*.rst"):
        if str(path) not in wanted:
            path.unlink()
    return pages


_PROTECTED = re.compile(r"(``.+?``|:[\w:+-]+:`[^`]*`|`[^`]*`_{0,2}|\$[^$]*\$)")


def escape_bars(line: str) -> str:
    """Escape ``|`` outside literals, roles and maths (plain-text norms, not substitutions)."""
    parts = _PROTECTED.split(line)
    for i in range(0, len(parts), 2):  # even parts are outside the protected spans
        parts[i] = re.sub(r"(?<!\\)\|", r"\\|", parts[i])
    return "".join(parts)


def resolve_object(dotted: str) -> Any:
    """The object a dotted name stands for (modules imported as needed)."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise AttributeError(dotted)
