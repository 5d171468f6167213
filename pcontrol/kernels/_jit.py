"""The switch between compiled kernels and the plain-numpy reference, and numba's cache.

* ``PCONTROL_NO_JIT=1`` (or numba not importable): :data:`JIT_ENABLED` is False, the
  decorators return the plain Python functions and the controllers and plants take their
  plain-numpy reference path (:class:`pcontrol.State` and friends).
* Kernels compile once per environment (``cache=True``): numba caches next to the sources
  (``pcontrol/kernels/__pycache__``); a stamp of every kernel source clears the cache when
  one changes (:func:`invalidate_stale`: numba alone would keep a kernel's stale callees
  from other files). When that folder is not writable (a read-only
  install) and ``NUMBA_CACHE_DIR`` is unset, :func:`cache_directory` picks a user cache
  folder (``$XDG_CACHE_HOME/pcontrol/numba``, else ``~/.cache/pcontrol/numba``, else the
  temporary folder) and puts it in ``NUMBA_CACHE_DIR`` before numba is imported; when no
  folder at all is writable, the kernels compile in memory at every start (no cache).

Imports: nothing of pcontrol (numba, when enabled).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "CACHE_DIR",
    "JIT_ENABLED",
    "cache_directory",
    "compiled",
    "invalidate_stale",
    "jit",
    "kernel_cache_folder",
    "structure",
]

_HERE = Path(__file__).resolve().parent


def _writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (created if missing): tried, not guessed."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".pcontrol-probe-"):
            pass
    except OSError:
        return False
    return True


def cache_directory(
    package: Path,
    environ: Mapping[str, str],
    writable: Callable[[Path], bool] = _writable,
) -> tuple[str, Path | None]:
    """Where numba should cache the kernels of ``package``.

    Args:
        package: The folder of the kernel sources (numba caches in its ``__pycache__``).
        environ: The environment (``NUMBA_CACHE_DIR``, ``XDG_CACHE_HOME``, ``HOME``).
        writable: Test of a folder (default: create a file in it).

    Returns:
        ``(how, folder)``: ``("user", None)`` when ``NUMBA_CACHE_DIR`` is set already,
        ``("in_tree", None)`` for numba's default, ``("fallback", folder)`` for a folder to
        put in ``NUMBA_CACHE_DIR``, ``("none", None)`` when nothing is writable.
    """
    if environ.get("NUMBA_CACHE_DIR"):
        return "user", None
    if writable(package / "__pycache__"):
        return "in_tree", None
    candidates = []
    if environ.get("XDG_CACHE_HOME"):
        candidates.append(Path(environ["XDG_CACHE_HOME"]) / "pcontrol" / "numba")
    if environ.get("HOME"):
        candidates.append(Path(environ["HOME"]) / ".cache" / "pcontrol" / "numba")
    user = environ.get("USER") or environ.get("USERNAME") or "user"
    candidates.append(Path(tempfile.gettempdir()) / f"pcontrol-numba-{user}")
    for folder in candidates:
        if writable(folder):
            return "fallback", folder
    return "none", None


def _numba_available() -> bool:
    if os.environ.get("PCONTROL_NO_JIT", "").strip() not in ("", "0"):
        return False
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        return False
    return True


def kernel_cache_folder(package: Path, cache_dir: str) -> Path:
    """The folder where numba caches the kernels of ``package``.

    ``package/__pycache__`` without a cache folder, else the subfolder numba names after
    the sources' directory (``UserProvidedCacheLocator.get_suitable_cache_subpath``).
    """
    if not cache_dir:
        return package / "__pycache__"
    source = os.path.abspath(package / "_jit.py")
    subpath = os.path.dirname(source)
    hashed = hashlib.sha1(subpath.encode()).hexdigest()
    return Path(cache_dir) / "_".join([os.path.split(subpath)[-1], hashed])


def invalidate_stale(folder: Path, sources: list[Path]) -> bool:
    """Remove the cached kernels in ``folder`` when any kernel source changed.

    numba keys each function's cache on its own source file only: a kernel that calls one
    of another file would keep the old callee after that file changed. One stamp of all
    the sources' contents (``pcontrol-kernels.sha1``) decides for all of them.

    Returns:
        Whether cached kernels were removed.
    """
    digest = hashlib.sha1()
    for source in sorted(sources):
        digest.update(source.name.encode())
        digest.update(source.read_bytes())
    stamp = folder / "pcontrol-kernels.sha1"
    try:
        if stamp.read_text() == digest.hexdigest():
            return False
    except OSError:
        pass
    removed = False
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for cached in folder.glob("*.nb[ic]"):
            cached.unlink(missing_ok=True)
            removed = True
        stamp.write_text(digest.hexdigest())
    except OSError:  # pragma: no cover - not writable after all: numba will say so
        pass
    return removed


_HOW, _FOLDER = cache_directory(_HERE, os.environ)
if _FOLDER is not None:
    os.environ["NUMBA_CACHE_DIR"] = str(_FOLDER)
if _HOW != "none":
    invalidate_stale(
        kernel_cache_folder(_HERE, os.environ.get("NUMBA_CACHE_DIR", "")),
        list(_HERE.glob("*.py")),
    )
JIT_ENABLED: bool = _numba_available()
"""Whether the compiled kernels are in use (False with ``PCONTROL_NO_JIT=1``)."""
CACHE_DIR: str = (
    os.environ.get("NUMBA_CACHE_DIR", "") if _HOW in ("user", "fallback") else str(_HERE)
)
"""Where the compiled kernels are cached ("" when nothing is writable)."""

if JIT_ENABLED and _FOLDER is not None:
    import numba.core.config

    numba.core.config.CACHE_DIR = str(_FOLDER)  # type: ignore[attr-defined]  # set at import


def jit(func: Callable[..., Any] | None = None, *, inline: bool = False) -> Any:
    """Compile ``func`` with numba (nopython, cached, numpy's float semantics).

    ``error_model="numpy"``: a float division by zero gives inf or NaN as in numpy (the
    kernels check for them) instead of raising. ``inline=True`` (``@jit(inline=True)``)
    inlines the function into its compiled callers (small helpers: a call between compiled
    functions costs more than their work). Without numba (or with ``PCONTROL_NO_JIT=1``)
    the function is returned as it is.
    """
    if func is None:
        return lambda f: jit(f, inline=inline)
    if not JIT_ENABLED:
        return func
    import numba

    return numba.njit(
        cache=_HOW != "none",
        error_model="numpy",
        nogil=True,
        inline="always" if inline else "never",
    )(func)


class _Plain:
    """A plain record of named fields: the structures' stand-in without numba."""

    __slots__: tuple[str, ...] = ()

    def __init__(self, *values: Any) -> None:
        for name, value in zip(self.__slots__, values, strict=True):
            object.__setattr__(self, name, value)


def structure(name: str, fields: tuple[str, ...], module: str) -> type:
    """A record type of named fields that compiled kernels read and write (a numba StructRef).

    The kernels take one such record instead of tens of arrays (one argument to unbox per
    call). Its arrays are the owner's numpy arrays themselves (no copy): what a kernel
    writes into them the owner sees, and Pinocchio's data can be held as views. Without
    numba, a plain record with the same fields.

    Args:
        name: Name of the record class (its numba type is ``name + "Type"``).
        fields: Field names, in the order the constructor takes them.
        module: ``__name__`` of the defining module (both classes are put in it, so that
            numba's cache can find the type again).

    Returns:
        The record class: ``cls(*values)``.
    """
    import sys

    namespace = sys.modules[module].__dict__
    if not JIT_ENABLED:
        cls = type(name, (_Plain,), {"__slots__": fields, "__module__": module})
        namespace[name] = cls
        return cls
    from numba.core import types
    from numba.experimental import structref

    def preprocess_fields(self, fields):
        return tuple((field, types.unliteral(typ)) for field, typ in fields)

    type_name = name + "Type"
    type_cls = type(
        type_name,
        (types.StructRef,),
        {"preprocess_fields": preprocess_fields, "__module__": module, "__qualname__": type_name},
    )
    structref.register(type_cls)
    proxy = type(name, (structref.StructRefProxy,), {"__module__": module, "__qualname__": name})
    structref.define_proxy(proxy, type_cls, list(fields))
    namespace[type_name] = type_cls
    namespace[name] = proxy
    return proxy


def compiled(kernel: Callable[..., Any], *examples: Any) -> Callable[..., Any]:
    """The compiled function of ``kernel`` for arguments of the types of ``examples``.

    Loaded from numba's cache (or compiled) now; calling it skips the dispatcher's type
    resolution, which costs about 1 us a call for a record argument. The caller must
    then always pass arguments of exactly these types (records of the same kind, arrays
    of the same dtype, dimension and C layout): the hot loops do. Without numba, the
    function itself.
    """
    if not JIT_ENABLED:
        return kernel
    import numba

    dispatcher: Any = kernel  # a numba Dispatcher when compiled
    return dispatcher.compile(tuple(numba.typeof(a) for a in examples))
