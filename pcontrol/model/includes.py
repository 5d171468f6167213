"""Included files: ``pcontrol:include`` (URDF) and ``<include>`` (MJCF), contained.

An ``include`` element of a ``pcontrol:closed_chain`` adds another URDF's tree (its links,
joints and materials, names prefixed) to the including file, fixed to one of its links
(the format: :mod:`pcontrol.model.urdf`); :func:`apply_includes` resolves them in place.
An MJCF ``<include file=...>`` is replaced by the children of the included file's
``<mujoco>`` element, as MuJoCo does (file names relative to the main file's folder,
nested includes allowed, each file at most once): :func:`expand_mjcf_includes`.

Containment: an included file must resolve (symbolic links followed) inside the including
file's folder, or, with ``package=``, inside that package's data folder
(:func:`example_robot_data_directory`); absolute paths and ``..`` that leave those roots
are refused unless the caller allows more folders (``include_roots``). An included file is
checked as the including one is (numbers, structure, inertials), and an error about it
names it and its line, never its content (:class:`pcontrol.model.xmltools.Source`).

Imports: lxml, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.model.xmltools`,
:mod:`pcontrol.model.urdf_checks`.
"""

from __future__ import annotations

import copy
import importlib.metadata
import importlib.util
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np
from lxml import etree

from ..errors import InvalidInputError, RobotDescriptionError
from .urdf_checks import check_inertials, check_numbers, check_structure
from .xmltools import Source, check_file, optional_numbers, parse_xml, required

__all__ = [
    "INCLUDE_PACKAGES",
    "Provenance",
    "apply_includes",
    "example_robot_data_directory",
    "expand_mjcf_includes",
    "include_roots",
]

INCLUDE_PACKAGES = ("example-robot-data",)
"""Packages an include may name with ``package=``."""
_MARK = "{https://pcontrol.readthedocs.io/provenance}source"


class Provenance:
    """Which file each element of a composed tree comes from.

    Elements copied from an included file carry a private attribute (removed by
    :meth:`strip` before the tree is given to another reader) pointing to its
    :class:`Source`; every other element comes from the main source.
    """

    def __init__(self, main: Source) -> None:
        self.sources = [main]

    @property
    def main(self) -> Source:
        """The file loaded."""
        return self.sources[0]

    def mark(self, element: etree._Element, source: Source) -> None:
        """Record that ``element`` (and everything inside it) comes from ``source``."""
        if source not in self.sources:
            self.sources.append(source)
        element.set(_MARK, str(self.sources.index(source)))

    def source_of(self, element: etree._Element) -> Source:
        """The source of an element (of its nearest marked ancestor)."""
        for el in (element, *element.iterancestors()):
            mark = el.get(_MARK)
            if mark is not None:
                return self.sources[int(mark)]
        return self.sources[0]

    @property
    def included(self) -> tuple[Source, ...]:
        """The included files' sources."""
        return tuple(self.sources[1:])

    def redact(self, text: str, root: etree._Element) -> str:
        """``text`` with the attribute values of included elements hidden.

        Every value of 3 characters or more becomes ``<included>``: a message of another
        reader about the composed tree quotes nothing of an included file.
        """
        secret = {
            value
            for el in root.iter()
            if isinstance(el.tag, str) and not self.source_of(el).quote
            for key, value in el.attrib.items()
            if len(value) >= 3 and key != _MARK
        }
        for value in sorted(secret, key=len, reverse=True):
            text = text.replace(value, "<included>")
        return text

    def strip(self, root: etree._Element) -> None:
        """Remove the marks (in place)."""
        for el in root.iter():
            if isinstance(el.tag, str) and _MARK in el.attrib:
                del el.attrib[_MARK]
        etree.cleanup_namespaces(root)


def include_roots(roots: Iterable[str | os.PathLike[str]] | None) -> tuple[Path, ...]:
    """The extra folders includes may resolve into, resolved and checked.

    Raises:
        InvalidInputError: A root that is not an existing folder.
    """
    if roots is None:
        return ()
    if isinstance(roots, (str, os.PathLike)):
        roots = [roots]
    if not isinstance(roots, (list, tuple, set, frozenset)):
        raise InvalidInputError(
            f"include_roots must be a folder or a list of folders, got {type(roots).__name__}",
            name="include_roots",
            expected="existing folders",
            received=type(roots).__name__,
        )
    out = []
    for root in roots:
        try:
            path = Path(root).expanduser().resolve()
            ok = path.is_dir()
        except (OSError, TypeError, ValueError):
            ok = False
        if not ok:
            raise InvalidInputError(
                f"include_roots: {root!r} is not an existing folder",
                name="include_roots",
                expected="existing folders",
                received=root,
            )
        out.append(path)
    return tuple(out)


def example_robot_data_directory() -> Path:
    """The ``robots`` directory of the installed ``example-robot-data`` package.

    The package ships URDF files but no Python loader (pip installs it under
    ``site-packages/cmeel.prefix``; conda and robotpkg under the environment's prefix).
    Searched in order: the environment variable ``EXAMPLE_ROBOT_DATA_MODEL_DIR``; the
    files the installed distribution lists (``importlib.metadata``); ``share`` under the
    location of an ``example_robot_data`` Python package; ``sys.prefix/share``.

    Returns:
        The directory holding ``ur_description``, ``panda_description``, ...

    Raises:
        RobotDescriptionError: The package is not installed (the message lists where it
            was looked for and how to install it).
    """
    suffix = Path("share", "example-robot-data", "robots")
    candidates: list[Path] = []
    env = os.environ.get("EXAMPLE_ROBOT_DATA_MODEL_DIR")
    if env:
        candidates.append(Path(env))
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        dist = None
    if dist is not None:
        marker = suffix.as_posix() + "/"
        for file in dist.files or ():
            text = file.as_posix()
            if marker in text:
                head = text[: text.index(marker)] + suffix.as_posix()
                candidates.append(Path(str(dist.locate_file(head))))
                break
    try:
        spec = importlib.util.find_spec("example_robot_data")
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.origin:
        # <prefix>/lib/pythonX.Y/site-packages/example_robot_data/__init__.py
        candidates.append(Path(spec.origin).resolve().parents[4] / suffix)
    candidates.append(Path(sys.prefix) / suffix)
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    raise RobotDescriptionError(
        "the example-robot-data package is not installed (looked in "
        f"{', '.join(str(c) for c in candidates)}); install it with "
        "'pip install example-robot-data' or set EXAMPLE_ROBOT_DATA_MODEL_DIR to its "
        "robots directory",
        package="example-robot-data",
        searched=tuple(str(c) for c in candidates),
    )


def _contained(
    file: str, base: Path, roots: Sequence[Path], source: Source, el: etree._Element
) -> Path:
    """The file an include names, resolved inside ``base`` or one of ``roots`` (internal)."""
    candidate = Path(file).expanduser()
    target = candidate if candidate.is_absolute() else base / candidate
    try:
        resolved = target.resolve()
        allowed = [base.resolve(), *roots]
    except (OSError, RuntimeError) as exc:  # too long, a loop of symbolic links
        reason = getattr(exc, "strerror", None) or exc  # a RuntimeError has no strerror
        raise source.error(el, f"included file {file!r} cannot be resolved: {reason}") from None
    if not any(resolved == root or resolved.is_relative_to(root) for root in allowed):
        raise source.error(
            el,
            f"included file {file!r} resolves outside the folders includes may read "
            f"({', '.join(str(r) for r in allowed)}): absolute paths and '..' that leave "
            "them are refused; pass include_roots=[folder, ...] to load_robot to allow "
            "another folder",
            file=file,
            allowed=tuple(str(r) for r in allowed),
        )
    try:
        check_file(resolved, "included file")
    except RobotDescriptionError as exc:
        raise RobotDescriptionError(
            f"{source.at(el)}: {exc.message}",
            path=str(resolved),
            line=el.sourceline,
            file=file,
            reason=exc.reason,
        ) from None
    return resolved


def _urdf_include_path(el: etree._Element, source: Source, roots: Sequence[Path]) -> Path:
    """The file a ``pcontrol:include`` names (internal)."""
    file = required(el, "file", source)
    package = el.get("package")
    if package is None:
        base = source.path.parent
    elif package == "example-robot-data":
        base = example_robot_data_directory()
    else:
        raise source.unknown(el, "package", package, INCLUDE_PACKAGES)
    return _contained(file, base, roots, source, el)


def apply_includes(
    root: etree._Element,
    chain: etree._Element,
    provenance: Provenance,
    ns: str,
    *,
    roots: Sequence[Path] = (),
    allow_nonphysical: bool = False,
) -> None:
    """Resolve the ``include`` children of ``chain`` into ``root``, in place.

    Each included file is checked as a URDF of its own (numbers, structure and, unless
    ``allow_nonphysical``, inertials) before its elements are copied.

    Args:
        root: The including URDF's ``<robot>`` element.
        chain: Its ``pcontrol:closed_chain`` element (the includes are removed from it).
        provenance: Records where the copied elements come from; its main source is the
            including file (relative file names resolve against its folder).
        ns: The specification namespace in lxml's ``{uri}`` form.
        roots: Extra folders includes may resolve into.
        allow_nonphysical: Skip the physical check of the included inertials.
    """
    source = provenance.main
    includes = chain.findall(f"{ns}include")
    for el in includes:
        where = source.at(el)
        prefix = el.get("prefix")
        if prefix is None:
            raise source.error(el, "<include> needs the attribute 'prefix' (it may be empty)")
        parent = required(el, "parent", source)
        target = _urdf_include_path(el, source, roots)
        inc = Source(target, quote=False, included_from=where)
        included = parse_xml(target, inc).getroot()
        if included.tag != "robot":
            raise inc.error(
                included, "the included file is not a URDF (its root element is not <robot>)"
            )
        check_numbers(included, inc)
        check_structure(included, lambda _el, inc=inc: inc)
        if not allow_nonphysical:
            check_inertials(included, inc)
        links = {x.get("name") for x in root.iter("link")}
        joints = {x.get("name") for x in root.iter("joint") if x.getparent() is root}
        if parent not in links:
            raise source.unknown(el, "link", parent, sorted(links)).relocate(
                suffix=" (the include's parent)"
            )
        inc_links = [x.get("name") for x in included.findall("link")]
        children = {x.find("child").get("link") for x in included.findall("joint")}
        base_link = next(name for name in inc_links if name not in children)
        new_links = {prefix + name for name in inc_links}
        new_joints = {prefix + x.get("name") for x in included.findall("joint")}
        new_joints.add(f"{prefix}mount")
        clash = (new_links & links) | (new_joints & joints)
        if clash:
            own = sorted(
                name
                for name in clash
                for x in root
                if x.get("name") == name and provenance.source_of(x) is source
            )
            raise source.error(
                el,
                f"including {target} with prefix {prefix!r} repeats the names of "
                f"{len(clash)} links or joints of this robot"
                f"{(' (' + ', '.join(own[:10]) + ')') if own else ''}; choose another prefix",
                file=str(target),
                names=tuple(own),
            )
        for child in included:
            if not isinstance(child.tag, str) or child.tag not in ("link", "joint", "material"):
                continue  # comments, transmissions, gazebo tags
            copied = _prefixed(child, prefix, target.parent)
            provenance.mark(copied, inc)
            root.append(copied)
        mount = etree.SubElement(root, "joint", name=f"{prefix}mount", type="fixed")
        mount.sourceline = el.sourceline
        etree.SubElement(mount, "parent", link=parent)
        etree.SubElement(mount, "child", link=prefix + base_link)
        xyz = optional_numbers(el, "xyz", source, 3, default=np.zeros(3))
        rpy = optional_numbers(el, "rpy", source, 3, default=np.zeros(3))
        etree.SubElement(
            mount,
            "origin",
            xyz=" ".join(repr(float(x)) for x in xyz),
            rpy=" ".join(repr(float(x)) for x in rpy),
        )
    for el in includes:
        chain.remove(el)


def _prefixed(element: etree._Element, prefix: str, directory: Path) -> etree._Element:
    """A copy of a URDF link, joint or material with prefixed names (internal)."""
    copied = copy.deepcopy(element)  # keeps the source lines
    copied.tail = None
    copied.set("name", prefix + copied.get("name", ""))
    if copied.tag == "joint":
        for tag in ("parent", "child"):
            ref = copied.find(tag)
            if ref is not None and ref.get("link") is not None:
                ref.set("link", prefix + ref.get("link"))
        mimic = copied.find("mimic")
        if mimic is not None and mimic.get("joint") is not None:
            mimic.set("joint", prefix + mimic.get("joint"))
    elif copied.tag == "link":
        for material in copied.iter("material"):
            if material.get("name"):
                material.set("name", prefix + material.get("name"))
        for tag in ("mesh", "texture"):
            for ref in copied.iter(tag):
                name = ref.get("filename")
                if name and "://" not in name and not Path(name).is_absolute():
                    ref.set("filename", str((directory / name).resolve()))
    elif copied.tag == "material":
        for ref in copied.iter("texture"):
            name = ref.get("filename")
            if name and "://" not in name and not Path(name).is_absolute():
                ref.set("filename", str((directory / name).resolve()))
    return copied


def expand_mjcf_includes(
    root: etree._Element,
    provenance: Provenance,
    check: Callable[[etree._Element, Source], None],
    *,
    roots: Sequence[Path] = (),
) -> None:
    """Replace every MJCF ``<include file=...>`` by the included file's content, in place.

    As MuJoCo: ``file`` is relative to the main file's folder (for nested includes too),
    the included file's root is ``<mujoco>`` and its children take the include's place;
    a file included twice is an error.

    Args:
        root: The main file's ``<mujoco>`` element (already checked by ``check``).
        provenance: Records where the spliced elements come from.
        check: Applied to each included file's root and source before it is spliced.
        roots: Extra folders includes may resolve into.
    """
    main = provenance.main
    seen = {main.path.resolve()}

    def expand(tree_root: etree._Element, source: Source) -> None:
        for el in list(tree_root.iter("include")):
            file = required(el, "file", source)
            target = _contained(file, main.path.parent, roots, source, el)
            if target in seen:
                raise source.error(el, "a file is included twice (MuJoCo refuses it too)")
            seen.add(target)
            inc = Source(target, quote=False, included_from=source.at(el))
            included = parse_xml(target, inc).getroot()
            if included.tag != "mujoco":
                raise inc.error(
                    included,
                    "the included file is not MJCF (its root element is not <mujoco>)",
                )
            check(included, inc)
            expand(included, inc)
            parent = el.getparent()
            position = parent.index(el)
            for offset, child in enumerate(c for c in included if isinstance(c.tag, str)):
                copied = copy.deepcopy(child)  # keeps the source lines (and nested marks)
                copied.tail = None
                if copied.get(_MARK) is None:
                    provenance.mark(copied, inc)
                parent.insert(position + offset, copied)
            parent.remove(el)

    expand(root, main)
