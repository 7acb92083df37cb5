"""Linear algebra shared by the planar and the 3D model: a banded Jacobian in the kernels'
layout unpacked into a dense or a sparse matrix, and the null space of a constraint Jacobian
(the linear stability's reduction).

scipy.sparse is imported inside the functions that use it, here and across ``rodsweep.model``
and ``rodsweep.solve`` (``# noqa: PLC0415 - lazy scipy``): scipy.sparse with scipy.sparse.linalg
costs 0.15-0.2 s per process on our machines, and a planar frequency, bisection or linear-
stability run needs it only on its fallbacks (a singular band step, a failed block elimination).
The 3D, Floquet and orbit solvers import it when they run. (scipy.linalg stays a module import:
numba's own numpy support imports it for BLAS at the first dispatch, numba.np.linalg.ensure_blas.)
tests/test_sweep.py checks that planar studies run in a fresh process never import it."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.linalg as sla


@lru_cache(maxsize=16)
def _band_index(n: int, bw: int, KL: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(src, rows, cols): the flat indices into B (n, bw) of the entries inside the n x n
    matrix, and their rows and columns there (cached per shape: read-only arrays)."""
    rows = np.repeat(np.arange(n), bw)
    cols = rows + np.tile(np.arange(bw) - KL, n)
    keep = (cols >= 0) & (cols < n)
    out = np.flatnonzero(keep), rows[keep], cols[keep]
    for a in out:
        a.flags.writeable = False
    return out


def dense_from_band(B: np.ndarray, KL: int) -> np.ndarray:
    """The n x n matrix A of a band array B (n, BW) in the kernels' layout, B[r, col - r + KL]
    = A[r, col]; entries outside the matrix are dropped."""
    n, bw = B.shape
    src, rows, cols = _band_index(n, bw, KL)
    A = np.zeros((n, n))
    A[rows, cols] = B.ravel()[src]
    return A


def csr_from_band(B: np.ndarray, KL: int):
    """The same matrix as :func:`dense_from_band`, sparse (scipy CSR), its zero entries left out."""
    import scipy.sparse as sp  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg

    n, bw = B.shape
    src, rows, cols = _band_index(n, bw, KL)
    vals = B.ravel()[src]
    nz = vals != 0.0
    return sp.csr_matrix((vals[nz], (rows[nz], cols[nz])), shape=(n, n))


def pin_band(B: np.ndarray, KL: int, fixed: np.ndarray) -> None:
    """Hold the unknowns ``fixed`` (bool mask) in the band array B (kernels' layout, C order),
    in place: their rows and columns become zero, their diagonal 1. A solve with the right-hand
    side 0 at ``fixed`` then returns 0 there and, elsewhere, the solution of the principal block
    of the free unknowns, with the band and the banded LU of the whole system."""
    if not B.flags.c_contiguous:
        raise ValueError("pin_band needs a C-contiguous band array")
    n, bw = B.shape
    src, rows, cols = _band_index(n, bw, KL)
    flat = B.reshape(-1)
    flat[src[fixed[rows] | fixed[cols]]] = 0.0
    B[np.flatnonzero(fixed), KL] = 1.0


def null_space(G: np.ndarray) -> np.ndarray:
    """Orthonormal basis of ker G for a constraint Jacobian G (m x n, m < n): the last n - m
    columns of Q in the complete QR factorization G^T = Q R (Golub & Van Loan, Matrix
    Computations, 4th ed., section 5.2.8), about 3x cheaper than the SVD and exact when G has
    full row rank, which the diagonal of R checks (|R_ii| > 1e-10 max |R_ii|); otherwise the
    SVD's basis (scipy.linalg.null_space), which finds the rank itself."""
    m, n = G.shape
    if 0 < m < n:
        Q, R = np.linalg.qr(G.T, mode="complete")
        d = np.abs(np.diag(R))
        if d.min() > 1e-10 * d.max():
            return Q[:, m:]
    return sla.null_space(G)
