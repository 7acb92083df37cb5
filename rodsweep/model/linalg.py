"""Dense linear algebra shared by the planar and the 3D model's linear stability: a banded
Jacobian unpacked into a dense array, and the null space of a constraint Jacobian."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.linalg as sla


@lru_cache(maxsize=16)
def _band_index(n: int, bw: int, KL: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices into B (n, bw) and into the dense n x n matrix of the entries inside it."""
    rows = np.repeat(np.arange(n), bw)
    cols = rows + np.tile(np.arange(bw) - KL, n)
    keep = (cols >= 0) & (cols < n)
    src, dst = np.flatnonzero(keep), rows[keep] * n + cols[keep]
    src.flags.writeable = dst.flags.writeable = False
    return src, dst


def dense_from_band(B: np.ndarray, KL: int) -> np.ndarray:
    """The n x n matrix A of a band array B (n, BW) in the kernels' layout, B[r, col - r + KL]
    = A[r, col]; entries outside the matrix are dropped."""
    n, bw = B.shape
    src, dst = _band_index(n, bw, KL)
    A = np.zeros(n * n)
    A[dst] = B.ravel()[src]
    return A.reshape(n, n)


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
