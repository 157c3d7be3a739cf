"""Small dense linear algebra for the per-step path, through LAPACK directly.

NumPy's `numpy.linalg` wrappers cost 10–25 µs per call on the 6×7 to 40×40 matrices of one
control step, mostly in Python-side checks; calling LAPACK through `scipy.linalg.lapack`
costs a few µs. Each function states what it computes; errors are raised as
`numpy.linalg.LinAlgError`.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack


def spd_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b for symmetric positive-definite A (Cholesky: dpotrf, dpotrs); an empty
    system (0 × 0, a task term with no rows this step) has the empty solution."""
    if A.shape[0] == 0:
        return np.zeros(b.shape)
    c, info = lapack.dpotrf(A, lower=0, clean=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"matrix is not positive definite (dpotrf info {info})")
    x, info = lapack.dpotrs(c, b, lower=0)
    return x


def spd_inverse(A: np.ndarray) -> np.ndarray:
    """A⁻¹ for symmetric positive-definite A, symmetric to round-off (Cholesky)."""
    inv = spd_solve(A, np.eye(A.shape[0]))
    return 0.5 * (inv + inv.T)


def null_space(A: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """Orthonormal basis (columns) of {z : A z = 0}, by column-pivoted QR of Aᵀ (dgeqp3).

    The rank is the number of |R_ii| above ``rtol`` · max(|R_00|, 1): a rank-revealing
    factorisation, cheaper than the SVD and as reliable for the well-separated ranks of task
    Jacobians.
    """
    m, n = A.shape
    if m == 0:
        return np.eye(n)
    padded = np.zeros((n, max(n, m)))
    padded[:, :m] = A.T
    qr, _, tau, _, info = lapack.dgeqp3(padded)
    if info != 0:
        raise np.linalg.LinAlgError(f"QR failed (dgeqp3 info {info})")
    diag = np.abs(np.diagonal(qr))
    rank = int(np.sum(diag > rtol * max(diag[0] if diag.size else 0.0, 1.0)))
    q, _, info = lapack.dorgqr(qr[:, :n], tau[:n])
    return q[:, rank:n]
