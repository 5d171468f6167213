"""Compiled kernels (numba) of the hot paths: the control step and the plant.

The kernels are the numeric glue between Pinocchio's calls, on buffers preallocated by
their owners (a controller, a plant): small dense linear algebra (:mod:`.linalg`). The
plain-numpy code they replace stays the reference (``PCONTROL_NO_JIT=1`` selects it):
:class:`pcontrol.State`, the distributors and the controllers' ``evaluate``.

It may import numpy and numba only (nothing else of pcontrol): it is part of the
foundation layer.
"""

from ._jit import CACHE_DIR, JIT_ENABLED, cache_directory, compiled, jit, structure

__all__ = ["CACHE_DIR", "JIT_ENABLED", "cache_directory", "compiled", "jit", "structure"]
