r"""Loading closed-chain robots: URDF with a loop specification, MJCF, bundled robots.

URDF cannot express loops. pcontrol keeps the loops and the actuation inside the URDF, in
one element of its own namespace, which URDF parsers (Pinocchio's, yourdfpy) ignore::

    <robot name="..." xmlns:pcontrol="https://pcontrol.readthedocs.io/closed-chain/1">
      ... links and joints of the OPEN tree ...
      <pcontrol:closed_chain>
        <pcontrol:loop name="loop12" type="point" frame1="tip1" frame2="tip2" rows="x y"/>
        <pcontrol:actuator joint="theta1" effort="1.0" armature="0.002"/>
        <pcontrol:independent joints="theta1 theta2"/>
        <pcontrol:gravity xyz="0 0 -9.81"/>
        <pcontrol:home>
          <pcontrol:joint name="theta1" position="1.0"/>
        </pcontrol:home>
        <pcontrol:variant name="vertical" gravity="0 -9.81 0" effort="5.0"/>
      </pcontrol:closed_chain>
    </robot>

Elements of ``pcontrol:closed_chain``:

``loop`` (one or more)
    ``name``; ``type`` = ``point`` (3D point coincidence: a spherical joint, or a revolute
    one in a plane) or ``weld`` (6D rigid attachment); ``frame1``, ``frame2``: URDF link
    names (or any Pinocchio frame name) on two different bodies; ``rows`` (optional):
    the residual rows kept, world axes among ``x y z`` (point) or ``x y z rx ry rz``
    (weld). Without ``rows``, rows that are identically zero (e.g. ``z`` of a loop in the
    xy plane) are dropped automatically (:class:`pcontrol.LoopClosure`).
``actuator`` (at least m)
    ``joint``; limits [N m or N]: ``effort`` (symmetric) or ``lower`` and ``upper``
    (default: the URDF ``<limit effort>``); ``armature`` [kg m^2 or kg] rotor inertia
    (default 0).
``independent`` (optional)
    ``joints``: the m independent coordinates, space separated (default: chosen among the
    actuated joints, see :class:`pcontrol.Robot`).
``gravity`` (optional)
    ``xyz`` [m/s^2]; default Pinocchio's (0, 0, -9.81).
``home`` (optional)
    ``joint`` children with ``name`` and ``position``: a guess of the home pose that fixes
    the assembly mode; joints not listed are 0. It is assembled at load time.
``variant`` (zero or more)
    ``name``; any of ``gravity`` (``xyz`` form) and ``effort`` (symmetric limits on every
    actuator): a named modification chosen with ``load_robot(..., variant=name)``.
``reference`` (optional)
    ``amplitude`` and ``frequency`` (m values each) [rad or m, rad/s]: sinusoids of the
    independent coordinates about the home pose, a demonstration trajectory inside the
    workspace (:meth:`pcontrol.Robot.reference_trajectory`).
``include`` (zero or more)
    Another URDF's tree, added to this one before anything else is read (e.g. the two arms
    of a cooperative closed chain, ``urdf/dual_arm.urdf``)::

        <pcontrol:include package="example-robot-data"
                          file="ur_description/urdf/ur5_robot.urdf"
                          prefix="arm1_" parent="world" xyz="-0.4 0 0" rpy="0 0 0"/>

    ``file``: the URDF, relative to this file's directory (or absolute), or, with
    ``package``, relative to that package's robot directory (``example-robot-data``: its
    ``share/example-robot-data/robots``, found by :func:`example_robot_data_directory`);
    ``prefix`` (required; empty is allowed for a single include): prepended to the name of
    every link, joint and material of the included file, so that several copies coexist;
    ``parent``: a link of this file or of an earlier include (prefixed name) to which the
    included file's root link is fixed, by a fixed joint ``<prefix>mount`` at ``xyz`` [m]
    and ``rpy`` [rad] (default 0). Only ``link``, ``joint`` and ``material`` elements are
    taken (transmissions and gazebo tags are dropped); relative mesh file names are made
    absolute. This file's own joints and loops may refer to included links by their
    prefixed names: such a file is a URDF only after composition, which
    :func:`composed_urdf` returns as plain text for any URDF tool.

MJCF files load through ``pin.buildModelAndConstraintsFromMJCF``: ``<equality><connect>``
elements become point closures; actuation comes from ``<actuator><motor joint=...>``
(limits ``forcerange`` if given, else ``ctrlrange`` x ``gear``), the home pose from
``<keyframe><key name="home" qpos=...>``, the independent coordinates from
``<custom><text name="pcontrol:independent" data="..."/>``, the demonstration trajectory
from ``<custom><numeric name="pcontrol:reference_amplitude" data="..."/>`` (and
``pcontrol:reference_frequency``), gravity from ``<option gravity>``. MuJoCo defines a
connect's second anchor at the model's reference pose (qpos0, the joints' ``ref``
values); Pinocchio 4.1 honours ``ref`` the same way, so joint positions mean what they
mean in MuJoCo (checked by the tests against the URDF).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from .errors import InvalidInputError, PControlError, RobotDescriptionError, UnknownNameError
from .robot import LoopClosure, Robot

__all__ = [
    "SPEC_NAMESPACE",
    "bundled_robots",
    "composed_urdf",
    "example_robot_data_directory",
    "load_robot",
    "robot_directory",
]

SPEC_NAMESPACE = "https://pcontrol.readthedocs.io/closed-chain/1"
_NS = f"{{{SPEC_NAMESPACE}}}"
_SPEC_ELEMENTS = (
    "loop",
    "actuator",
    "independent",
    "gravity",
    "home",
    "variant",
    "reference",
    "include",
)
_INCLUDE_PACKAGES = ("example-robot-data",)
_URDF_SUFFIXES = (".urdf",)
_MJCF_SUFFIXES = (".xml", ".mjcf")


def robot_directory() -> Path:
    """Directory of the bundled robot descriptions (``urdf/``)."""
    installed = Path(__file__).resolve().parent / "urdf"
    if installed.is_dir():
        return installed
    return Path(__file__).resolve().parent.parent / "urdf"


def bundled_robots() -> dict[str, dict[str, Path]]:
    """Bundled robots: name -> {"urdf": path, "mjcf": path} (formats that exist)."""
    found: dict[str, dict[str, Path]] = {}
    directory = robot_directory()
    if not directory.is_dir():
        return found
    for path in sorted(directory.iterdir()):
        if path.suffix in _URDF_SUFFIXES:
            found.setdefault(path.stem, {})["urdf"] = path
        elif path.suffix in _MJCF_SUFFIXES:
            found.setdefault(path.stem, {})["mjcf"] = path
    return found


def load_robot(
    name_or_path: str | os.PathLike[str],
    *,
    format: str | None = None,
    variant: str | None = None,
    gravity: Sequence[float] | None = None,
    torque_limits: Any = None,
    independent: Sequence[str] | None = None,
    **robot_options: Any,
) -> Robot:
    """Load a closed-chain robot: a bundled name or a path to a URDF or MJCF file.

    Args:
        name_or_path: A bundled robot's name (``pcontrol robots`` lists them, e.g.
            ``"redundant_2dof"``) or a path to a ``.urdf`` (with a ``pcontrol:closed_chain``
            element) or an MJCF ``.xml`` file.
        format: ``"urdf"`` or ``"mjcf"``: which description of a bundled robot to load
            (default URDF when both exist), or how to read a path with another suffix.
        variant: A variant defined in the description (e.g. ``"vertical"``).
        gravity: Gravity vector (3,) [m/s^2], overriding the description.
        torque_limits: Actuator limits overriding the description: a scalar or (n_a,)
            effort, or ``(lower, upper)`` arrays [N m or N].
        independent: Independent coordinates overriding the description (joint names).
        **robot_options: Passed to :class:`pcontrol.Robot` (e.g. ``singularity``).

    Returns:
        The robot, with its home pose assembled.

    Raises:
        UnknownNameError: Unknown bundled robot, variant, joint or frame (lists the valid).
        RobotDescriptionError: Missing file, malformed XML, malformed specification.
        LoopClosureError: Loops that cannot be closed.
    """
    path, fmt = _resolve(name_or_path, format)
    spec = _read_urdf(path) if fmt == "urdf" else _read_mjcf(path)
    if variant is not None:
        variants = spec.pop("variant_table")
        if variant not in variants:
            raise UnknownNameError("variant", variant, variants, where=str(path))
        changes = variants[variant]
        if "gravity" in changes:
            spec["gravity"] = changes["gravity"]
        if "effort" in changes:
            spec["torque_limits"] = changes["effort"]
    else:
        spec.pop("variant_table")
    if gravity is not None:
        spec["gravity"] = gravity
    if torque_limits is not None:
        spec["torque_limits"] = torque_limits
    if independent is not None:
        spec["independent_joints"] = tuple(independent)
    spec.update(robot_options)
    model = spec.pop("model")
    closures = spec.pop("closures")
    actuated = spec.pop("actuated_joints")
    return Robot(model, closures, actuated, **spec)


# ---------------------------------------------------------------------- resolution
def _resolve(name_or_path: str | os.PathLike[str], fmt: str | None) -> tuple[Path, str]:
    if fmt is not None and fmt not in ("urdf", "mjcf"):
        raise InvalidInputError(
            f"unknown robot description format {fmt!r}; valid: 'urdf', 'mjcf'",
            name="format",
            expected=("urdf", "mjcf"),
            received=fmt,
        )
    text = os.fspath(name_or_path)
    bundled = bundled_robots()
    if text in bundled:
        formats = bundled[text]
        chosen = fmt or ("urdf" if "urdf" in formats else "mjcf")
        if chosen not in formats:
            raise UnknownNameError("format", chosen, formats, where=f"bundled robot {text!r}")
        return formats[chosen], chosen
    path = Path(text).expanduser()
    looks_like_path = path.suffix != "" or os.sep in text or (os.altsep or "/") in text
    if not looks_like_path:
        raise UnknownNameError("robot", text, bundled, where="bundled robots")
    if not path.is_file():
        raise RobotDescriptionError(
            f"robot description file not found: {path} (bundled robots: "
            f"{', '.join(bundled) or 'none'})",
            path=str(path),
        )
    if fmt is None:
        if path.suffix.lower() in _URDF_SUFFIXES:
            fmt = "urdf"
        elif path.suffix.lower() in _MJCF_SUFFIXES:
            fmt = "mjcf"
        else:
            raise RobotDescriptionError(
                f"cannot tell the format of {path} from its suffix; pass format='urdf' or "
                "format='mjcf'",
                path=str(path),
            )
    return path, fmt


def _parse_xml(path: Path) -> etree._ElementTree:
    try:
        return etree.parse(str(path), etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError as exc:
        raise RobotDescriptionError(
            f"malformed XML in {path}: {exc.msg} (line {exc.lineno})",
            path=str(path),
            line=exc.lineno,
        ) from None
    except OSError as exc:
        raise RobotDescriptionError(f"cannot read {path}: {exc}", path=str(path)) from None


def _floats(
    element: etree._Element, attribute: str, path: Path, size: int | None = None
) -> np.ndarray:
    text = element.get(attribute)
    tag = etree.QName(element).localname
    if text is None:
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag}> needs the attribute {attribute!r}",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        )
    try:
        values = np.array([float(x) for x in text.split()])
    except ValueError:
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag} {attribute}={text!r}> is not a list of numbers",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        ) from None
    if size is not None and values.size != size:
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag} {attribute}> needs {size} numbers, "
            f"got {values.size}",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        )
    return values


def _required(element: etree._Element, attribute: str, path: Path) -> str:
    value = element.get(attribute)
    if value is None:
        tag = etree.QName(element).localname
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag}> needs the attribute {attribute!r}",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        )
    return value


# ---------------------------------------------------------------------- includes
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


def composed_urdf(name_or_path: str | os.PathLike[str]) -> str:
    """The URDF text of a description with its ``pcontrol:include`` elements resolved.

    A plain URDF of the whole tree (the included links and joints prefixed, the mount
    joints added), still holding its ``pcontrol:closed_chain`` element without the
    ``include`` children: any URDF tool can read it, and :func:`load_robot` loads it to
    the same robot.

    Args:
        name_or_path: A bundled robot's name or a path to a URDF file.

    Returns:
        The composed URDF text.

    Raises:
        RobotDescriptionError: As :func:`load_robot` for a missing or malformed file or
            include.
    """
    path, _ = _resolve(name_or_path, "urdf")
    root, _ = _composed_root(path)
    etree.indent(root, space="  ")
    return etree.tostring(root, encoding="unicode")


def _apply_includes(root: etree._Element, chain: etree._Element, path: Path) -> None:
    """Resolve the ``include`` children of ``chain`` into ``root``, in place (internal)."""
    includes = chain.findall(f"{_NS}include")
    for el in includes:
        where = f"{path}:{el.sourceline}"
        prefix = _required(el, "prefix", path)
        parent = _required(el, "parent", path)
        target = _include_path(el, path)
        included = _parse_xml(target).getroot()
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
        xyz = _floats(el, "xyz", path, 3) if el.get("xyz") is not None else np.zeros(3)
        rpy = _floats(el, "rpy", path, 3) if el.get("rpy") is not None else np.zeros(3)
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
    file = _required(el, "file", path)
    package = el.get("package")
    if package is None:
        target = Path(file).expanduser()
        if not target.is_absolute():
            target = path.parent / target
    elif package == "example-robot-data":
        target = example_robot_data_directory() / file
    else:
        raise UnknownNameError(
            "package", package, _INCLUDE_PACKAGES, where=f"{path}:{el.sourceline}"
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


# ---------------------------------------------------------------------- URDF
def _closed_chain_element(root: etree._Element, path: Path) -> etree._Element:
    """The one ``pcontrol:closed_chain`` element of a URDF, its children checked (internal)."""
    chains = root.findall(f"{_NS}closed_chain")
    if len(chains) != 1:
        raise RobotDescriptionError(
            f"{path}: expected exactly one <pcontrol:closed_chain> element (namespace "
            f"{SPEC_NAMESPACE}) describing the loops and the actuation, found {len(chains)}; "
            "see pcontrol.description for the format, or build the robot in code with "
            "pcontrol.Robot(model, closures, actuated_joints)",
            path=str(path),
        )
    chain = chains[0]
    for child in chain:
        qname = etree.QName(child)
        if qname.namespace != SPEC_NAMESPACE or qname.localname not in _SPEC_ELEMENTS:
            raise RobotDescriptionError(
                f"{path}:{child.sourceline}: unknown element <{qname.localname}> in "
                f"<pcontrol:closed_chain>; valid elements: {', '.join(_SPEC_ELEMENTS)}",
                path=str(path),
                line=child.sourceline,
                name=qname.localname,
                valid=_SPEC_ELEMENTS,
            )
    return chain


def _composed_root(path: Path) -> tuple[etree._Element, etree._Element]:
    """A URDF's root element with its includes resolved, and its closed-chain element."""
    root = _parse_xml(path).getroot()
    if root.tag != "robot":
        raise RobotDescriptionError(
            f"{path} is not a URDF file (root element <{root.tag}>, expected <robot>)",
            path=str(path),
        )
    chain = _closed_chain_element(root, path)
    _apply_includes(root, chain, path)
    return root, chain


def _read_urdf(path: Path) -> dict[str, Any]:
    root, chain = _composed_root(path)
    try:
        model = pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(
            f"Pinocchio cannot build a model from {path}: {exc}", path=str(path)
        ) from None
    closures = []
    for el in chain.findall(f"{_NS}loop"):
        rows = el.get("rows")
        try:
            closures.append(
                LoopClosure(
                    name=_required(el, "name", path),
                    frame1=_required(el, "frame1", path),
                    frame2=_required(el, "frame2", path),
                    kind=el.get("type", "point"),  # type: ignore[arg-type]
                    rows=None if rows is None else tuple(rows.split()),
                )
            )
        except PControlError as exc:
            exc.args = (f"{path}:{el.sourceline}: {exc.message}",)
            raise
    actuated, lower, upper, armature = [], [], [], []
    for el in chain.findall(f"{_NS}actuator"):
        joint = _required(el, "joint", path)
        if not model.existJointName(joint):
            raise UnknownNameError(
                "joint", joint, list(model.names)[1:], where=f"{path}:{el.sourceline}"
            )
        actuated.append(joint)
        if el.get("effort") is not None:
            effort = float(_floats(el, "effort", path, 1)[0])
            lo, hi = -effort, effort
        elif el.get("lower") is not None or el.get("upper") is not None:
            lo = float(_floats(el, "lower", path, 1)[0])
            hi = float(_floats(el, "upper", path, 1)[0])
        else:
            effort = float(model.effortLimit[model.idx_vs[model.getJointId(joint)]])
            lo, hi = -effort, effort
        lower.append(lo)
        upper.append(hi)
        armature.append(float(_floats(el, "armature", path, 1)[0]) if el.get("armature") else 0.0)
    spec: dict[str, Any] = {
        "model": model,
        "closures": closures,
        "actuated_joints": tuple(actuated),
        "torque_limits": (np.array(lower), np.array(upper)),
        "armature": np.array(armature),
        "name": root.get("name"),
        "source": str(path),
    }
    independent = chain.findall(f"{_NS}independent")
    if independent:
        spec["independent_joints"] = tuple(_required(independent[0], "joints", path).split())
    gravity = chain.findall(f"{_NS}gravity")
    if gravity:
        spec["gravity"] = _floats(gravity[0], "xyz", path, 3)
    home = chain.findall(f"{_NS}home")
    if home:
        spec["home"] = {
            _required(j, "name", path): float(_floats(j, "position", path, 1)[0])
            for j in home[0].findall(f"{_NS}joint")
        }
    reference = chain.findall(f"{_NS}reference")
    if reference:
        spec["reference"] = (
            _floats(reference[0], "amplitude", path),
            _floats(reference[0], "frequency", path),
        )
    variants: dict[str, dict[str, Any]] = {}
    for el in chain.findall(f"{_NS}variant"):
        changes: dict[str, Any] = {}
        if el.get("gravity") is not None:
            changes["gravity"] = _floats(el, "gravity", path, 3)
        if el.get("effort") is not None:
            changes["effort"] = float(_floats(el, "effort", path, 1)[0])
        variants[_required(el, "name", path)] = changes
    spec["variant_table"] = variants
    spec["variants"] = tuple(variants)
    return spec


# ---------------------------------------------------------------------- MJCF
def _read_mjcf(path: Path) -> dict[str, Any]:
    tree = _parse_xml(path)
    root = tree.getroot()
    if root.tag != "mujoco":
        raise RobotDescriptionError(
            f"{path} is not an MJCF file (root element <{root.tag}>, expected <mujoco>)",
            path=str(path),
        )
    try:
        model, point_constraints, _frame_constraints = pin.buildModelAndConstraintsFromMJCF(
            str(path)
        )
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(
            f"Pinocchio cannot build a model from {path}: {exc}", path=str(path)
        ) from None
    connects = root.findall("equality/connect")
    if not connects:
        raise RobotDescriptionError(
            f"{path}: no <equality><connect> element: pcontrol needs the loop closures",
            path=str(path),
        )
    closures = _mjcf_closures(model, connects, list(point_constraints), path)
    actuated, lower, upper = [], [], []
    for el in root.findall("actuator/motor"):
        joint = _required(el, "joint", path)
        if not model.existJointName(joint):
            raise UnknownNameError(
                "joint", joint, list(model.names)[1:], where=f"{path}:{el.sourceline}"
            )
        actuated.append(joint)
        if el.get("forcerange") is not None:
            lo, hi = _floats(el, "forcerange", path, 2)
        elif el.get("ctrlrange") is not None:
            gear = float(_floats(el, "gear", path)[0]) if el.get("gear") else 1.0
            lo, hi = sorted(gear * _floats(el, "ctrlrange", path, 2))
        else:
            lo, hi = -np.inf, np.inf
        lower.append(lo)
        upper.append(hi)
    if not actuated:
        raise RobotDescriptionError(
            f"{path}: no <actuator><motor joint=...> element: pcontrol needs the actuated joints",
            path=str(path),
        )
    spec: dict[str, Any] = {
        "model": model,
        "closures": closures,
        "actuated_joints": tuple(actuated),
        "torque_limits": (np.array(lower), np.array(upper)),
        "name": root.get("model"),
        "source": str(path),
        "variant_table": {},
    }
    option = root.find("option")
    spec["gravity"] = (
        _floats(option, "gravity", path, 3)
        if option is not None and option.get("gravity") is not None
        else np.array([0.0, 0.0, -9.81])
    )
    for key in root.findall("keyframe/key"):
        if key.get("name") == "home" and key.get("qpos") is not None:
            spec["home"] = _floats(key, "qpos", path, model.nq)
    for text in root.findall("custom/text"):
        if text.get("name") == "pcontrol:independent":
            spec["independent_joints"] = tuple(_required(text, "data", path).split())
    for numeric in root.findall("custom/numeric"):
        if numeric.get("name") in ("pcontrol:reference_amplitude", "pcontrol:reference_frequency"):
            key = numeric.get("name").split("_", 1)[1]
            spec.setdefault("_reference", {})[key] = _floats(numeric, "data", path)
    if "_reference" in spec:
        ref = spec.pop("_reference")
        spec["reference"] = (ref.get("amplitude"), ref.get("frequency"))
    return spec


def _mjcf_closures(
    model: pin.Model, connects: list[etree._Element], constraints: list, path: Path
) -> list[LoopClosure]:
    """Closures from Pinocchio's parsed connect constraints, named after the XML."""
    remaining = list(constraints)
    closures = []
    for index, el in enumerate(connects):
        body1 = _required(el, "body1", path)
        body2 = el.get("body2")
        if body2 is None:
            raise RobotDescriptionError(
                f"{path}:{el.sourceline}: a connect to the world is not a loop closure of the "
                "tree; give body2",
                path=str(path),
                line=el.sourceline,
            )
        ids = []
        for body in (body1, body2):
            if not model.existFrame(body):
                raise UnknownNameError(
                    "body", body, [f.name for f in model.frames], where=str(path)
                )
            ids.append(model.frames[model.getFrameId(body)].parentJoint)
        anchor = _floats(el, "anchor", path, 3) if el.get("anchor") else np.zeros(3)
        match = next(
            (
                c
                for c in remaining
                if (c.joint1_id, c.joint2_id) == tuple(ids)
                and np.allclose(c.joint1_placement.translation, _body_point(model, body1, anchor))
            ),
            None,
        )
        if match is None:
            raise RobotDescriptionError(
                f"{path}:{el.sourceline}: Pinocchio did not return a constraint for this connect",
                path=str(path),
                line=el.sourceline,
            )
        remaining.remove(match)
        name = el.get("name") or f"connect{index}"
        frame1, frame2 = f"{name}_anchor1", f"{name}_anchor2"
        for fname, jid, placement in (
            (frame1, match.joint1_id, match.joint1_placement),
            (frame2, match.joint2_id, match.joint2_placement),
        ):
            parent_frame = model.getFrameId(model.names[jid], pin.FrameType.JOINT)
            model.addFrame(
                pin.Frame(fname, jid, parent_frame, pin.SE3(placement), pin.FrameType.OP_FRAME)
            )
        closures.append(LoopClosure(name, frame1, frame2, "point"))
    return closures


def _body_point(model: pin.Model, body: str, point: np.ndarray) -> np.ndarray:
    """A point given in a body frame, expressed in its parent joint frame."""
    frame = model.frames[model.getFrameId(body)]
    return frame.placement.act(point)
