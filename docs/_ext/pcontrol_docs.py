"""Sphinx extension of pcontrol's documentation: the API pages, aliases, docstring text.

* ``builder-inited``: the API reference is written into ``docs/api/`` (not committed) by
  :mod:`pcontrol_api` from ``pcontrol.__all__`` and the package's modules.
* ``missing-reference``: one object is reachable under several names
  (``pcontrol.Robot``, ``pcontrol.model.Robot``, ``pcontrol.model.robot.Robot``) and
  docstrings use all of them, relative to their own module. A reference Sphinx cannot
  resolve is looked up by importing it and mapped to the object's documented name.
* ``autodoc-skip-member`` skips NamedTuple fields, which the class docstring documents
  under "Attributes" (they would be described twice).
* ``autodoc-process-docstring``: plain-text norms ``|x|`` stay text; napoleon does not read
  an attribute's summary ``"A v (k,): ..."`` as ``"type: description"``.
* ``pcontrol-exception-tree``: the exception tree of :mod:`pcontrol.errors` as a nested
  list, read from the classes.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from pcontrol_api import canonical_names, data_module, escape_bars, resolve_object, write_api
from sphinx.util.docutils import SphinxDirective

__all__ = ["ExceptionTree", "escape_plain_text", "missing_reference", "setup", "skip_member"]

# ---------------------------------------------------------------------- references


class _Aliases:
    def __init__(self) -> None:
        self.canonical = canonical_names()
        self.by_id: dict[int, str] = {}
        for full, target in self.canonical.items():
            if full == target:
                try:
                    obj = resolve_object(full)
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
                obj = resolve_object(head)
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
        obj = resolve_object(f"{modname}.{clsname.split('.')[0]}")
    except (AttributeError, ImportError, ValueError):
        return None
    if not (inspect.isclass(obj) or inspect.isfunction(obj)):
        return data_module(clsname) if modname == "pcontrol" else None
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
def escape_plain_text(app, what, name, obj, options, lines) -> None:
    """Make ``|x|`` (a norm, in pcontrol's plain-text maths) text, not a substitution.

    pcontrol's docstrings write norms and absolute values as ``|J_a^T tau - u|`` for
    ``help()``; reStructuredText would read them as substitution references. Literals,
    roles and ``::`` blocks are left alone. ``docs/formulation.md`` (and the other
    documents of ``docs/``) become links to their page.
    """
    literal_block = False
    block_indent = 0
    for n, line in enumerate(lines):
        for page in ("formulation", "architecture", "notes"):  # the repository's documents
            line = line.replace(f"``docs/{page}.md``", f":doc:`docs/{page}.md </{page}>`")
        lines[n] = line
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_block:
            if stripped and indent <= block_indent:
                literal_block = False
            else:
                continue
        if "|" in line:
            lines[n] = escape_bars(line)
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
        """The list, parsed as reStructuredText."""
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
