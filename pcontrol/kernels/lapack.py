r"""LAPACK routines called from compiled kernels, through scipy's ``cython_lapack``.

The addresses of scipy's Cython LAPACK functions (the route numba's own ``np.linalg``
takes) are bound to symbol names once at import
(``numba.extending.get_cython_function_address``, ``llvmlite.binding.add_symbol``), so
that kernels call them as external functions and stay cacheable. Without numba
(``PCONTROL_NO_JIT=1``) the same addresses are called through ``ctypes``, with the
same arguments.

Every argument is a pointer (Fortran calling convention): kernels pass ``array.ctypes``
of int32 (``np.intc``) and float64 buffers, scalars as one-element slices.

* :data:`dlasv2`: the SVD of a 2 x 2 upper triangular matrix (singular values to high
  relative accuracy, and the rotations);
* :data:`dlasd7`, :data:`dlasd4`: the deflation and the secular equation of LAPACK's
  divide-and-conquer SVD (``dbdsdc``: ``dlasd6`` merges two diagonal blocks and one
  appended row with them, then solves for every root in ``dlasd8``).

Imports: numpy, ctypes, scipy (``cython_lapack``), numba and llvmlite when enabled.
"""

from __future__ import annotations

import ctypes

from ._jit import JIT_ENABLED

__all__ = ["dlasd4", "dlasd7", "dlasv2"]

# name: (argument kinds: "i" int*, "d" double*), as scipy.linalg.cython_lapack declares
_SIGNATURES = {
    "dlasv2": "ddddddddd",
    "dlasd7": "iiiiiddddddddddiiiiiiididdi",
    "dlasd4": "iiddddddi",
}


def _address(name: str) -> int:
    try:
        from numba.extending import get_cython_function_address

        return get_cython_function_address("scipy.linalg.cython_lapack", name)
    except ImportError:  # pragma: no cover - numba is a dependency
        import scipy.linalg.cython_lapack as lapack

        capsule = lapack.__pyx_capi__[name]
        get = ctypes.pythonapi.PyCapsule_GetPointer
        get.restype, get.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
        get_name = ctypes.pythonapi.PyCapsule_GetName
        get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
        return get(capsule, get_name(capsule))


def _bind(name: str):
    kinds = _SIGNATURES[name]
    address = _address(name)
    if JIT_ENABLED:
        import llvmlite.binding as ll
        from numba import types

        symbol = f"pcontrol_lapack_{name}"
        ll.add_symbol(symbol, address)
        pointer = {"i": types.CPointer(types.intc), "d": types.CPointer(types.float64)}
        return types.ExternalFunction(symbol, types.void(*(pointer[k] for k in kinds)))
    prototype = ctypes.CFUNCTYPE(None, *(ctypes.c_void_p for _ in kinds))
    function = prototype(address)

    def call(*args):
        function(*(a.data if hasattr(a, "data") else a for a in args))

    call.__name__ = name
    return call


dlasv2 = _bind("dlasv2")
"""``dlasv2(f, g, h, ssmin, ssmax, snr, csr, snl, csl)``: [[f, g], [0, h]] = its SVD."""
dlasd7 = _bind("dlasd7")
"""``dlasd7(icompq, nl, nr, sqre, k, d, z, zw, vf, vfw, vl, vlw, alpha, beta, dsigma,
idx, idxp, idxq, perm, givptr, givcol, ldgcol, givnum, ldgnum, c, s, info)``."""
dlasd4 = _bind("dlasd4")
"""``dlasd4(n, i, d, z, delta, rho, sigma, work, info)``: the i-th root."""
