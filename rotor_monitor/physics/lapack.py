"""Eigenvalues of a real square matrix with LAPACK ``dgeev``, called without holding the GIL.

numpy's ``linalg.eigvals`` holds the GIL for a single matrix, so a second thread cannot solve the
next speed sample while the first finishes the current one in Python. This calls the very same
routine of the very same library (``dgeev`` of the OpenBLAS that numpy's wheel bundles, the ILP64
build numpy itself calls) through ctypes, which releases the GIL for the call. The matrix is laid out
as numpy lays it out (a column-major copy) and the workspace is the size LAPACK asks for, as numpy
asks it, so the eigenvalues are bit-identical to ``numpy.linalg.eigvals`` (test/test_lapack.py).

``available()`` says whether the library was found; :func:`eigvals` falls back to numpy otherwise.
"""

from __future__ import annotations

import ctypes
import threading
from pathlib import Path

import numpy as np

_SYMBOL = "scipy_dgeev_64_"  # numpy 2 wheels: scipy-openblas64, prefixed and ILP64-suffixed names
_I64 = ctypes.c_int64


def _load() -> object | None:
    libs = Path(np.__file__).resolve().parent.parent / "numpy.libs"
    for path in sorted(libs.glob("libscipy_openblas64_*.so")):
        try:
            fn = getattr(ctypes.CDLL(str(path)), _SYMBOL)
        except (OSError, AttributeError):
            continue
        # jobvl, jobvr, n, a, lda, wr, wi, vl, ldvl, vr, ldvr, work, lwork, info, len(jobvl), len(jobvr):
        # passed as ready-made ctypes objects (see _Workspace._args), so no argtypes conversion per call
        fn.restype = None
        return fn
    return None


_DGEEV = _load()
_JOB_N = ctypes.create_string_buffer(b"N")
_LOCAL = threading.local()


def available() -> bool:
    """True when numpy's bundled LAPACK was found (else :func:`eigvals` is numpy's)."""
    return _DGEEV is not None


class _Workspace:
    """One thread's buffers and integer arguments for dgeev of one size."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.a = np.empty((n, n), dtype=np.float64)  # A^T in C order = A in column-major order
        self.wr = np.empty(n)
        self.wi = np.empty(n)
        self.dummy = np.empty(1)
        self.n_arg = _I64(n)
        self.one = _I64(1)
        self.info = _I64(0)
        query = np.empty(1)
        self.lwork = _I64(-1)
        self._call(query)
        self.lwork = _I64(max(int(query[0]), 3 * n, 1))  # the optimal size LAPACK reports, as numpy uses
        self.work = np.empty(self.lwork.value)

    def _call(self, work: np.ndarray) -> None:
        args = self._args(work)
        _DGEEV(*args)  # type: ignore[misc]

    def _args(self, work: np.ndarray) -> tuple[object, ...]:
        """The 16 arguments, built once per work buffer (the buffers never move)."""
        cached = getattr(self, "_cached_args", None)
        if cached is not None and cached[0] is work:
            return cached[1]
        ptr = ctypes.c_void_p
        args = (
            _JOB_N,
            _JOB_N,
            ctypes.byref(self.n_arg),
            ptr(self.a.ctypes.data),
            ctypes.byref(self.n_arg),
            ptr(self.wr.ctypes.data),
            ptr(self.wi.ctypes.data),
            ptr(self.dummy.ctypes.data),
            ctypes.byref(self.one),
            ptr(self.dummy.ctypes.data),
            ctypes.byref(self.one),
            ptr(work.ctypes.data),
            ctypes.byref(self.lwork),
            ctypes.byref(self.info),
            ctypes.c_size_t(1),
            ctypes.c_size_t(1),
        )
        self._cached_args = (work, args)
        return args

    def eigvals(self, matrix: np.ndarray) -> np.ndarray:
        np.copyto(self.a, matrix.T)  # column-major layout, as numpy's linalg copies its input
        self._call(self.work)
        if self.info.value != 0:
            raise np.linalg.LinAlgError(f"dgeev: info {self.info.value} (eigenvalues did not converge)")
        out = np.empty(self.n, dtype=complex)
        out.real = self.wr
        out.imag = self.wi
        return out


def eigvals(matrix: np.ndarray) -> np.ndarray:
    """All eigenvalues (complex, LAPACK's order) of a finite real square float64 matrix, GIL released."""
    if _DGEEV is None or matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1] or matrix.dtype != np.float64:
        return np.asarray(np.linalg.eigvals(matrix), dtype=complex)
    n = matrix.shape[0]
    if n == 0:
        return np.zeros(0, dtype=complex)
    spaces = getattr(_LOCAL, "spaces", None)
    if spaces is None:
        spaces = _LOCAL.spaces = {}
    space = spaces.get(n)
    if space is None:
        space = spaces[n] = _Workspace(n)
    return space.eigvals(matrix)


__all__ = ["available", "eigvals"]
