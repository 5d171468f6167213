"""Sphinx extension of pcontrol's documentation: the API pages, aliases, the exception tree.

* At ``builder-inited`` the API reference is written into ``docs/api/`` (not committed)
  from the code itself: one page per name of ``pcontrol.__all__`` (its canonical
  documentation) and one page per module of every subpackage (its docstring, the objects
  it defines that are not top-level public, links to those that are). A symbol added to
  ``__all__`` or a new module therefore appears without editing the docs;
  ``tests/test_docs.py`` checks the generated sources cover ``pcontrol.__all__``.
* ``missing-reference``: one object is reachable under several names
  (``pcontrol.Robot``, ``pcontrol.model.Robot``, ``pcontrol.model.robot.Robot``) and
  docstrings use all of them, relative to their own module. A reference Sphinx cannot
  resolve is looked up by importing it and mapped to the object's documented name.
* ``autodoc-skip-member`` skips NamedTuple and dataclass fields that the class docstring
  already documents under "Attributes" (they would be described twice).
* ``pcontrol-exception-tree``: the exception tree of :mod:`pcontrol.errors` as a nested
  list, read from the classes.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)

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


def _kind(obj: Any) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj):
        return "function"
    return "data"


def _group(obj: Any, name: str) -> str:
    module = getattr(obj, "__module__", None) if _kind(obj) != "data" else None
    if module is None:
        module = _data_module(name) or "pcontrol"
    for prefix, title in GROUPS.items():
        if module == prefix or module.startswith(prefix + "."):
            return title
    return OTHER_GROUP


def _data_module(name: str) -> str | None:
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


def _directive(kind: str, target: str) -> list[str]:
    if kind == "data":
        return [f".. autodata:: {target}", ""]
    if kind == "function":
        return [f".. autofunction:: {target}", ""]
    return [
        f".. auto{kind}:: {target}",
        "   :members:",
        "   :show-inheritance:",
        "",
    ]


def symbol_page(name: str, obj: Any) -> str:
    """The page of ``pcontrol.<name>``."""
    lines = [f".. _api-{name}:", "", *_title(f"pcontrol.{name}")]
    module = getattr(obj, "__module__", None) if _kind(obj) != "data" else _data_module(name)
    if module and module != "pcontrol":
        lines += [f"Defined in :mod:`{module}`.", ""]
    lines += [".. currentmodule:: pcontrol", "", *_directive(_kind(obj), name)]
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
        lines += _directive(_kind(obj), full_name(modname, name))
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
    return _escape_bars(first)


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


# ---------------------------------------------------------------------- references


def _resolve_object(dotted: str) -> Any:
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


class _Aliases:
    def __init__(self) -> None:
        self.canonical = canonical_names()
        self.by_id: dict[int, str] = {}
        for full, target in self.canonical.items():
            if full == target:
                try:
                    obj = _resolve_object(full)
                except (AttributeError, ImportError):
                    continue
                if inspect.isclass(obj) or inspect.isfunction(obj):
                    self.by_id[id(obj)] = target
        self.by_last: dict[str, set[str]] = {}
        for target in self.canonical.values():
            self.by_last.setdefault(target.rsplit(".", 1)[-1], set()).add(target)

    def documented_name(self, dotted: str) -> str | None:
        if dotted in self.canonical:
            return self.canonical[dotted]
        parts = dotted.split(".")
        for i in range(len(parts), 0, -1):
            head = ".".join(parts[:i])
            try:
                obj = _resolve_object(head)
            except (AttributeError, ImportError, ValueError):
                continue
            base = self.canonical.get(head) or self.by_id.get(id(obj))
            if base is None and (inspect.isclass(obj) or inspect.isfunction(obj)):
                base = self.by_id.get(id(obj))
            if base is not None:
                return ".".join([base, *parts[i:]])
        return None


_EXTERNAL_ALIASES = {"np": "numpy", "npt": "numpy.typing", "pin": "pinocchio", "sp": "scipy"}


def _defining_module(modname: str | None, clsname: str | None) -> str | None:
    """The module that defines the documented object (its docstring's names are relative to it)."""
    if not modname or not clsname:
        return None
    try:
        obj = _resolve_object(f"{modname}.{clsname.split('.')[0]}")
    except (AttributeError, ImportError, ValueError):
        return None
    if not (inspect.isclass(obj) or inspect.isfunction(obj)):
        return _data_module(clsname) if modname == "pcontrol" else None
    return getattr(obj, "__module__", None)


def _candidates(
    target: str, modname: str | None, clsname: str | None, refdoc: str = ""
) -> list[str]:
    out = []
    contexts = [modname, _defining_module(modname, clsname)]
    page = refdoc.rsplit("/", 1)[-1]
    if refdoc.startswith("api/generated/") and not clsname:  # a function's or data's page
        contexts.append(_defining_module(*page.rsplit(".", 1)))
    for context in contexts:
        if context and clsname:
            out.append(f"{context}.{clsname}.{target}")
        if context:
            parts = context.split(".")
            out += [".".join([*parts[:i], target]) for i in range(len(parts), 0, -1)]
    out += [target, f"pcontrol.{target}"]
    return list(dict.fromkeys(out))


def missing_reference(app, env, node, contnode):
    """Resolve a Python reference through the object's documented name.

    A dotted name wrapped over two lines loses its whitespace. ``np.``, ``pin.`` and
    ``npt.`` prefixes are the projects' usual import aliases: they
    are tried as ``numpy.``, ``pinocchio.`` and ``numpy.typing.`` in the stored
    inventories.
    """
    if node.get("refdomain") != "py":
        return None
    from sphinx.ext import intersphinx

    # a dotted name wrapped over two docstring lines ("Class.\n    attr") has no spaces
    target = re.sub(r"\s+", "", node["reftarget"]).lstrip(".~")
    head, _, rest = target.partition(".")
    if head in _EXTERNAL_ALIASES and rest:
        new = node.deepcopy()
        new["reftarget"] = f"{_EXTERNAL_ALIASES[head]}.{rest}"
        return intersphinx.missing_reference(app, env, new, contnode)
    aliases: _Aliases = app.env._pcontrol_aliases  # type: ignore[attr-defined]
    domain = env.domains["py"]
    candidates = [
        aliases.documented_name(c)
        for c in _candidates(
            target, node.get("py:module"), node.get("py:class"), node.get("refdoc", "")
        )
    ]
    if "." not in target and len(aliases.by_last.get(target, ())) == 1:
        candidates += list(aliases.by_last[target])  # a unique public name, from anywhere
    for documented in candidates:
        if documented is None or documented == node["reftarget"]:
            continue
        for reftype in (node["reftype"], "obj"):
            ref = domain.resolve_xref(
                env, node["refdoc"], app.builder, reftype, documented, node, contnode
            )
            if ref is not None:
                return ref
    return None


def builder_inited(app) -> None:
    """Write the API sources and load the alias table."""
    write_api(Path(app.srcdir) / "api")
    app.env._pcontrol_aliases = _Aliases()


# ---------------------------------------------------------------------- autodoc


_ALIAS_DOC = re.compile(r"^Alias for field number \d+$")


def skip_member(app, what, name, obj, skip, options):
    """Skip NamedTuple fields: the class docstring documents them under "Attributes"."""
    if _ALIAS_DOC.match((getattr(obj, "__doc__", None) or "").strip()):
        return True
    return None


# ---------------------------------------------------------------------- docstring text

# literals, roles and interpreted text, inside which nothing is escaped
_PROTECTED = re.compile(r"(``.+?``|:[\w:+-]+:`[^`]*`|`[^`]*`_{0,2}|\$[^$]*\$)")


def _escape_bars(line: str) -> str:
    parts = _PROTECTED.split(line)
    for i in range(0, len(parts), 2):  # even parts are outside the protected spans
        parts[i] = re.sub(r"(?<!\\)\|", r"\\|", parts[i])
    return "".join(parts)


def escape_plain_text(app, what, name, obj, options, lines) -> None:
    """Make ``|x|`` (a norm, in pcontrol's plain-text maths) text, not a substitution.

    pcontrol's docstrings write norms and absolute values as ``|J_a^T tau - u|`` for
    ``help()``; reStructuredText would read them as substitution references. Literals,
    roles and ``::`` blocks are left alone.
    """
    literal_block = False
    block_indent = 0
    for n, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_block:
            if stripped and indent <= block_indent:
                literal_block = False
            else:
                continue
        if "|" in line:
            lines[n] = _escape_bars(line)
        if line.rstrip().endswith("::"):
            literal_block, block_indent = True, indent


def _plain_attribute_docstrings() -> None:
    """Napoleon reads ``"text: more"`` in an attribute's first line as ``"type: description"``.

    pcontrol gives types as annotations, never in that form, and writes summaries such as
    ``"A v (k,): zero for a tangent velocity"``: the whole first line is the description.
    """
    from sphinx.ext.napoleon.docstring import GoogleDocstring

    def _consume_inline_attribute(self):
        lines = [self._lines.next(), *self._dedent(self._consume_to_end())]
        return "", self.__class__(lines, self._config).lines()

    GoogleDocstring._consume_inline_attribute = _consume_inline_attribute


# ---------------------------------------------------------------------- the exception tree


class ExceptionTree(SphinxDirective):
    """``.. pcontrol-exception-tree::``: the exception and warning classes as a nested list."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        from pcontrol import errors

        classes = [
            getattr(errors, n)
            for n in getattr(errors, "__all__", dir(errors))
            if inspect.isclass(getattr(errors, n, None))
            and issubclass(getattr(errors, n), BaseException)
        ]
        roots = [c for c in classes if not any(b in classes for b in c.__bases__)]
        lines: list[str] = []

        def add(cls, depth: int) -> None:
            doc = inspect.getdoc(cls) or ""
            summary = doc.split("\n\n", 1)[0].replace("\n", " ").strip()
            bases = ", ".join(b.__name__ for b in cls.__bases__ if b not in classes)
            extra = f" (also a ``{bases}``)" if bases else ""
            lines.append(f"{'  ' * depth}* :exc:`pcontrol.errors.{cls.__name__}`{extra}: {summary}")
            lines.append("")
            for sub in classes:
                if cls in sub.__bases__:
                    add(sub, depth + 1)

        for root in roots:
            add(root, 0)
        container = nodes.container()
        self.state.nested_parse(StringList(lines, source="pcontrol.errors"), 0, container)
        return container.children


def setup(app):
    """Register the extension."""
    app.connect("builder-inited", builder_inited)
    app.connect("missing-reference", missing_reference)
    app.connect("autodoc-skip-member", skip_member)
    app.connect("autodoc-process-docstring", escape_plain_text, priority=400)
    _plain_attribute_docstrings()
    app.add_directive("pcontrol-exception-tree", ExceptionTree)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


__all__ = [
    "GROUPS",
    "api_index",
    "canonical_names",
    "missing_reference",
    "module_page",
    "modules",
    "public_symbols",
    "symbol_page",
    "write_api",
]
