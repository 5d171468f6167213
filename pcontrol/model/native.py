"""What the C++ readers say: urdfdom's and Pinocchio's messages captured, never left on stderr.

urdfdom prints its errors on the process's standard error (file descriptor 2, from C++)
and Pinocchio raises only "The XML stream does not contain a valid URDF model"; some of
urdfdom's errors do not even fail the load (an ``<inertial>`` it cannot read is dropped).
:func:`captured_stderr` redirects file descriptor 2 into a temporary file around a call,
and :func:`native_messages` turns what was written there into messages without the C++
source locations. :func:`pinocchio_message` does the same for the text of Pinocchio's
exceptions (``From file: ... message: ...``).

The redirection is process-wide for its duration: another thread writing to stderr at
that moment would be captured too.

Imports: standard library only.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Captured", "captured_stderr", "native_messages", "pinocchio_message"]

_LOCATION = re.compile(r"^\s*at line \d+ in \S+\s*$")
_PREFIX = re.compile(r"^\s*(Error|Warning|Info|Debug):\s*", re.IGNORECASE)


class Captured:
    """The text written on file descriptor 2 inside :func:`captured_stderr`."""

    def __init__(self) -> None:
        self.text = ""


@contextmanager
def captured_stderr() -> Iterator[Captured]:
    """Redirect file descriptor 2 (C/C++ ``stderr``, ``std::cerr``) into a buffer.

    Yields:
        A :class:`Captured` whose ``text`` is set when the block ends.
    """
    captured = Captured()
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with tempfile.TemporaryFile() as buffer:
            os.dup2(buffer.fileno(), 2)
            try:
                yield captured
            finally:
                os.dup2(saved, 2)
                buffer.seek(0)
                captured.text = buffer.read().decode("utf-8", errors="replace")
    finally:
        os.close(saved)


def native_messages(text: str) -> list[str]:
    """The messages of urdfdom's (console_bridge's) output, one per message.

    ``Error:   Joint [j] has no known type [x]``, then ``at line 566 in .../joint.cpp``,
    becomes ``Joint [j] has no known type [x]``: the source locations are dropped.
    """
    messages = []
    for line in text.splitlines():
        if not line.strip() or _LOCATION.match(line):
            continue
        messages.append(_PREFIX.sub("", line).strip())
    return messages


def pinocchio_message(exc: BaseException) -> str:
    """The message of a Pinocchio exception without its C++ file and function."""
    text = str(exc)
    if "message:" in text:
        text = text.split("message:", 1)[1]
    return " ".join(text.split())
