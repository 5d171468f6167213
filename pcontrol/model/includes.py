"""``pcontrol:include``: composing a URDF tree from other URDF files.

An ``include`` element of a ``pcontrol:closed_chain`` adds another URDF's tree (its links,
joints and materials, names prefixed) to the including file, fixed to one of its links
(the format: :mod:`pcontrol.model.urdf`). :func:`apply_includes` resolves them in place;
:func:`example_robot_data_directory` finds the robots of the ``example-robot-data``
package, the one named package an include may refer to.

Imports: lxml, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.model.xmltools`.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import sys
from pathlib import Path

import numpy as np
from lxml import etree

from ..errors import RobotDescriptionError, UnknownNameError
from .xmltools import floats, parse_xml, required

__all__ = ["INCLUDE_PACKAGES", "apply_includes", "example_robot_data_directory"]

INCLUDE_PACKAGES = ("example-robot-data",)
"""Packages an include may name with ``package=``."""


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


def apply_includes(root: etree._Element, chain: etree._Element, path: Path, ns: str) -> None:
    """Resolve the ``include`` children of ``chain`` into ``root``, in place.

    Args:
        root: The including URDF's ``<robot>`` element.
        chain: Its ``pcontrol:closed_chain`` element (the includes are removed from it).
        path: The including file (relative file names resolve against its directory).
        ns: The specification namespace in lxml's ``{uri}`` form.
    """
    includes = chain.findall(f"{ns}include")
    for el in includes:
        where = f"{path}:{el.sourceline}"
        prefix = required(el, "prefix", path)
        parent = required(el, "parent", path)
        target = _include_path(el, path)
        included = parse_xml(target).getroot()
        if included.tag != "robot":
            raise RobotDescriptionError(
                f"{where}: the included {target} is not a URDF file (root element "
                f"<{included.tag}>, expected <robot>)",
                path=str(target),
                line=el.sourceline,
            )
        links = {x.get("name") for x in root.iter("link")}
        joints = {x.get("name") for x in root.iter("joint") if x.getparent() is root}
        if parent not in links:
            raise UnknownNameError("link", parent, sorted(links), where=f"{where} (include parent)")
        inc_links = [x.get("name") for x in included.findall("link")]
        children = {x.find("child").get("link") for x in included.findall("joint")}
        roots = [name for name in inc_links if name not in children]
        if len(roots) != 1:
            raise RobotDescriptionError(
                f"{where}: the included {target} has {len(roots)} root links {roots}; a URDF "
                "tree has exactly one",
                path=str(target),
                line=el.sourceline,
            )
        new_links = {prefix + name for name in inc_links}
        new_joints = {prefix + x.get("name") for x in included.findall("joint")}
        new_joints.add(f"{prefix}mount")
        clash = sorted((new_links & links) | (new_joints & joints))
        if clash:
            raise RobotDescriptionError(
                f"{where}: including {target} with prefix {prefix!r} repeats the names "
                f"{clash}; choose another prefix",
                path=str(target),
                line=el.sourceline,
                names=tuple(clash),
            )
        for child in included:
            if not isinstance(child.tag, str) or child.tag not in ("link", "joint", "material"):
                continue  # comments, transmissions, gazebo tags
            copy = _prefixed(child, prefix, target.parent)
            root.append(copy)
        mount = etree.SubElement(root, "joint", name=f"{prefix}mount", type="fixed")
        etree.SubElement(mount, "parent", link=parent)
        etree.SubElement(mount, "child", link=prefix + roots[0])
        xyz = floats(el, "xyz", path, 3) if el.get("xyz") is not None else np.zeros(3)
        rpy = floats(el, "rpy", path, 3) if el.get("rpy") is not None else np.zeros(3)
        etree.SubElement(
            mount,
            "origin",
            xyz=" ".join(repr(float(x)) for x in xyz),
            rpy=" ".join(repr(float(x)) for x in rpy),
        )
    for el in includes:
        chain.remove(el)


def _include_path(el: etree._Element, path: Path) -> Path:
    """The file an ``include`` element names (internal)."""
    file = required(el, "file", path)
    package = el.get("package")
    if package is None:
        target = Path(file).expanduser()
        if not target.is_absolute():
            target = path.parent / target
    elif package == "example-robot-data":
        target = example_robot_data_directory() / file
    else:
        raise UnknownNameError(
            "package", package, INCLUDE_PACKAGES, where=f"{path}:{el.sourceline}"
        )
    if not target.is_file():
        raise RobotDescriptionError(
            f"{path}:{el.sourceline}: included file not found: {target}",
            path=str(target),
            line=el.sourceline,
        )
    return target


def _prefixed(element: etree._Element, prefix: str, directory: Path) -> etree._Element:
    """A copy of a URDF link, joint or material with prefixed names (internal)."""
    copy = etree.fromstring(etree.tostring(element))
    etree.cleanup_namespaces(copy)  # e.g. the xacro namespace of generated URDFs
    copy.tail = None
    copy.set("name", prefix + copy.get("name", ""))
    if copy.tag == "joint":
        for tag in ("parent", "child"):
            ref = copy.find(tag)
            if ref is not None and ref.get("link") is not None:
                ref.set("link", prefix + ref.get("link"))
        mimic = copy.find("mimic")
        if mimic is not None and mimic.get("joint") is not None:
            mimic.set("joint", prefix + mimic.get("joint"))
    elif copy.tag == "link":
        for material in copy.iter("material"):
            if material.get("name"):
                material.set("name", prefix + material.get("name"))
        for tag in ("mesh", "texture"):
            for ref in copy.iter(tag):
                name = ref.get("filename")
                if name and "://" not in name and not Path(name).is_absolute():
                    ref.set("filename", str((directory / name).resolve()))
    return copy
