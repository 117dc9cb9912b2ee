"""workbench.core.linalg: structure-exploiting symbolic solves agree with LAPACK and flag indefiniteness."""
import casadi as ca
import numpy as np
import pytest

from workbench.core.linalg import cholesky_solve, diagonal_blocks, sparse_cholesky, structured_solve


def _pattern_matrix(blocks, rng):
    """A random SPD matrix that is block diagonal under a permutation, as SX with that pattern."""
    n = sum(len(b) for b in blocks)
    A = np.zeros((n, n))
    for b in blocks:
        R = rng.normal(size=(len(b), len(b)))
        A[np.ix_(b, b)] = R @ R.T + len(b) * np.eye(len(b))
    sym = ca.SX.sym("A", ca.Sparsity.dense(n, n))
    S = ca.SX(n, n)
    for i in range(n):
        for j in range(n):
            if A[i, j] != 0.0:
                S[i, j] = sym[i, j]
    return A, sym, S


def test_diagonal_blocks_finds_the_decoupled_joint():
    sp = ca.Sparsity.dense(4, 4)
    A = ca.sparsify(ca.DM([[1, 0, 0, 0], [0, 1, 1, 1], [0, 1, 1, 1], [0, 1, 1, 1]]))
    assert diagonal_blocks(A.sparsity()) == [[0], [1, 2, 3]]
    assert diagonal_blocks(sp) == [[0, 1, 2, 3]]
    with pytest.raises(ValueError, match="square"):
        diagonal_blocks(ca.Sparsity.dense(2, 3))


@pytest.mark.parametrize("blocks", [[[0], [1, 2, 3]], [[0, 2], [1]], [[0, 1, 2, 3, 4]], [[3], [0, 4], [1, 2]]])
def test_structured_solve_matches_lapack(blocks):
    rng = np.random.default_rng(len(blocks))
    A, sym, S = _pattern_matrix(blocks, rng)
    n = A.shape[0]
    b = ca.SX.sym("b", n)
    f = ca.Function("f", [sym, b], [structured_solve(S, b)])
    rhs = rng.normal(size=n)
    np.testing.assert_allclose(np.asarray(f(A, rhs)).ravel(), np.linalg.solve(A, rhs), rtol=1e-12, atol=1e-12)


def test_sparse_cholesky_solves_and_skips_structural_zeros():
    rng = np.random.default_rng(3)
    blocks = [list(range(0, 10)), list(range(10, 40))]
    A, sym, S = _pattern_matrix(blocks, rng)
    b = ca.SX.sym("b", 40)
    order, L, pd = sparse_cholesky(S)
    assert len(L) < 40 * 41 // 2  # the zero block between the two groups gets no entries
    f = ca.Function("f", [sym, b], [cholesky_solve(order, L, b), pd])
    rhs = rng.normal(size=40)
    x, ok = f(A, rhs)
    assert float(ok) == 1.0
    np.testing.assert_allclose(np.asarray(x).ravel(), np.linalg.solve(A, rhs), rtol=1e-10, atol=1e-12)
    A_bad = A.copy()
    A_bad[12, 12] = -1.0  # indefinite: flagged (the direction is then not used)
    assert float(f(A_bad, rhs)[1]) == 0.0
