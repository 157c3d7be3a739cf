"""The LAPACK helpers against NumPy's reference implementations."""

import numpy as np
import pytest

from wbc.linalg import null_space, spd_inverse, spd_solve


def test_spd_solve_and_inverse() -> None:
    rng = np.random.default_rng(0)
    for n in (1, 3, 7, 20):
        B = rng.normal(size=(n, n))
        A = B @ B.T + 0.1 * np.eye(n)
        b = rng.normal(size=n)
        np.testing.assert_allclose(spd_solve(A, b), np.linalg.solve(A, b), rtol=1e-10)
        np.testing.assert_allclose(spd_inverse(A), np.linalg.inv(A), rtol=1e-9, atol=1e-12)
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        spd_solve(-np.eye(3), np.ones(3))


@pytest.mark.parametrize("m,n,rank", [(6, 7, 6), (3, 7, 3), (7, 7, 5), (9, 7, 4), (0, 4, 0),
                                      (2, 2, 0)])
def test_null_space_is_an_orthonormal_complement(m, n, rank) -> None:
    rng = np.random.default_rng(m * 10 + n)
    A = rng.normal(size=(m, rank)) @ rng.normal(size=(rank, n)) if m and rank else np.zeros(
        (m, n))
    Z = null_space(A)
    assert Z.shape == (n, n - rank)
    np.testing.assert_allclose(A @ Z, 0.0, atol=1e-10)
    np.testing.assert_allclose(Z.T @ Z, np.eye(n - rank), atol=1e-12)
