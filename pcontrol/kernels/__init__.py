"""Compiled kernels (numba) of the hot paths: the control step and the plant.

The kernels are the numeric glue between Pinocchio's calls, on records of buffers
preallocated by their owners (a controller's :class:`~pcontrol.control.fused.FusedStep`,
a compiled plant):

* :mod:`._jit`: the switch (``PCONTROL_NO_JIT=1``), numba's cache folder, the records
  (:func:`structure`) and the compiled entry points (:func:`compiled`);
* :mod:`.linalg`: LU, Cholesky, Householder QR, one-sided Jacobi condition numbers;
* :mod:`.lapack`, :mod:`.structured`: LAPACK routines through scipy's ``cython_lapack``
  (numba's own route), and with them the exact condition number of block-structured
  matrices (the dependent closure Jacobian of legs meeting at a shared body);
* :mod:`.kinematics`: closure residual, A, Adot, J, Jdot from Pinocchio's data;
* :mod:`.step`, :mod:`.control`, :mod:`.force`, :mod:`.distribution`: the control step
  (its record, the two kernels around the regressor, the force law, the closed-form
  redistributions and the in-place QP's arrays);
* :mod:`.dynamics`, :mod:`.rk4`: the compiled plants' stages;
* :mod:`.canonical`: conventions both paths share (the null-space basis; numpy only).

The plain-numpy code they replace stays the reference (``jit=False`` or
``PCONTROL_NO_JIT=1`` select it): :class:`pcontrol.State`, the distributors, the
controllers' ``evaluate`` and the simulator's reference loops.

It may import numpy, numba and scipy's LAPACK only (nothing else of pcontrol): it is part
of the foundation layer.
"""

from ._jit import (
    CACHE_DIR,
    JIT_ENABLED,
    cache_directory,
    compiled,
    invalidate_stale,
    jit,
    kernel_cache_folder,
    structure,
)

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
