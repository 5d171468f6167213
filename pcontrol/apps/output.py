"""A results folder written all at once: a temporary folder next to it, moved into place.

:func:`results_folder` refuses an empty name, a file, and an existing folder that is not
empty unless ``overwrite``; the work is written into a temporary folder created next to
the target (same file system), renamed into place when it succeeds and removed when it
fails, so that a failed run leaves nothing half-written (and the folders it had to create
are removed again).

Imports: :mod:`pcontrol.errors`.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import InvalidInputError, OutputError

__all__ = ["check_results_folder", "results_folder"]


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_results_folder(out: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """The results folder ``out``, refused if it cannot be (re)written.

    Raises:
        InvalidInputError: An empty name.
        OutputError: ``out`` is a file, lies under a file, or is a folder that is not
            empty (without ``overwrite``).
    """
    text = os.fspath(out)
    if not str(text).strip():
        raise InvalidInputError(
            "the results folder needs a name (an empty one would write into the current folder)",
            name="out",
            expected="a folder name",
            received=text,
        )
    path = Path(text).expanduser()
    try:
        if path.exists() and not path.is_dir():
            raise OutputError(
                f"{path} exists and is not a folder; choose another --out",
                path=str(path),
                reason="not a folder",
            )
        if path.is_dir() and any(path.iterdir()) and not overwrite:
            raise OutputError(
                f"{path} exists and is not empty; pass --overwrite (overwrite=True) to "
                "replace it, or choose another --out",
                path=str(path),
                reason="not empty",
            )
        for parent in path.absolute().parents:
            if parent.exists():
                if not parent.is_dir():
                    raise OutputError(
                        f"cannot create {path}: {parent} is a file",
                        path=str(path),
                        reason="under a file",
                    )
                break
    except OutputError:
        raise
    except OSError as exc:  # e.g. no permission to look into a parent
        raise OutputError(
            f"cannot use {path}: {_reason(exc)}", path=str(path), reason=_reason(exc)
        ) from None
    return path


@contextmanager
def results_folder(out: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[Path]:
    """Write a results folder all at once.

    Yields:
        The temporary folder to write into; on success it becomes ``out`` (replacing an
        existing ``out`` when ``overwrite``), on failure it is removed.

    Raises:
        InvalidInputError: An empty name.
        OutputError: As :func:`check_results_folder`, or a place that cannot be written.
    """
    path = check_results_folder(out, overwrite=overwrite)
    absolute = path.absolute()
    created = [p for p in reversed(absolute.parents) if not p.exists()]
    try:
        absolute.parent.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(dir=absolute.parent, prefix=f".{absolute.name}.tmp-"))
        mask = os.umask(0)
        os.umask(mask)
        work.chmod(0o777 & ~mask)
    except OSError as exc:
        _remove_created(created)
        raise OutputError(
            f"cannot write the results to {path}: {_reason(exc)}",
            path=str(path),
            reason=_reason(exc),
        ) from None
    try:
        yield work
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        _remove_created(created)
        raise
    try:
        if absolute.exists():
            old = Path(tempfile.mkdtemp(dir=absolute.parent, prefix=f".{absolute.name}.old-"))
            os.replace(absolute, old / "previous")
            os.replace(work, absolute)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(work, absolute)
    except OSError as exc:
        shutil.rmtree(work, ignore_errors=True)
        raise OutputError(
            f"cannot move the results into {path}: {_reason(exc)}",
            path=str(path),
            reason=_reason(exc),
        ) from None


def _remove_created(created: list[Path]) -> None:
    """Remove the (empty) folders made for a results folder that was not written."""
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()
