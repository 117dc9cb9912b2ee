"""Small symbolic linear algebra that exploits structure: what the compiled hot paths are made of.

* :func:`structured_solve` — x = A⁻¹b for a small symbolic matrix (the mass matrix H(q) of
  q̈ = H⁻¹(u − h), §3.3): A is split into the diagonal blocks of its structural pattern (SCARA,
  eq. 3.33–3.36: joint 1 decouples, one 3×3 block remains), blocks of size ≤ 3 are inverted by
  their adjugate, larger ones go to ``casadi.solve``. Fewer operations in q̈ mean a smaller
  exact Hessian of every roll-out cost built from it (SCARA HL = 12: ≈125k → ≈75k SX nodes).
* :func:`sparse_cholesky` / :func:`cholesky_solve` — an unrolled Cholesky factorisation that
  skips structural zeros (fill-in is tracked, the order is CasADi's AMD), for the Newton step
  of the whole-solve Functions; positive definiteness is an output, not an exception.

Both are plain SX expressions: they are differentiated, code-generated and compiled like the
rest of a model.
"""
from __future__ import annotations

import casadi as ca

__all__ = ["diagonal_blocks", "structured_solve", "sparse_cholesky", "cholesky_solve"]


def diagonal_blocks(sparsity: ca.Sparsity) -> list[list[int]]:
    """Index sets of the connected components of a square pattern (rows i, j connected when
    A_ij or A_ji is structurally nonzero), each sorted, in order of their first index."""
    n = sparsity.size1()
    if sparsity.size2() != n:
        raise ValueError(f"sparsity: expected a square pattern, got {sparsity.size1()}×{sparsity.size2()}")
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    rows, colind = sparsity.row(), sparsity.colind()
    for j in range(n):
        for k in range(colind[j], colind[j + 1]):
            a, b = root(rows[k]), root(j)
            if a != b:
                parent[max(a, b)] = min(a, b)
    blocks: dict[int, list[int]] = {}
    for i in range(n):
        blocks.setdefault(root(i), []).append(i)
    return sorted(blocks.values(), key=lambda b: b[0])


def _adjugate_solve(A: ca.SX, b: ca.SX) -> list:
    """x = adj(A) b / det(A) for 1×1, 2×2, 3×3 (Cramer's rule: a handful of operations; for
    the well-conditioned mass matrices it serves, as accurate as a factorisation)."""
    k = A.shape[0]
    if k == 1:
        return [b[0] / A[0, 0]]
    if k == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        return [(A[1, 1] * b[0] - A[0, 1] * b[1]) / det, (A[0, 0] * b[1] - A[1, 0] * b[0]) / det]
    cof = [[None] * 3 for _ in range(3)]
    for i in range(3):
        r = [a for a in range(3) if a != i]
        for j in range(3):
            c = [a for a in range(3) if a != j]
            minor = A[r[0], c[0]] * A[r[1], c[1]] - A[r[0], c[1]] * A[r[1], c[0]]
            cof[i][j] = minor if (i + j) % 2 == 0 else -minor
    det = A[0, 0] * cof[0][0] + A[0, 1] * cof[0][1] + A[0, 2] * cof[0][2]
    return [(cof[0][i] * b[0] + cof[1][i] * b[1] + cof[2][i] * b[2]) / det for i in range(3)]


def structured_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """x with A x = b, block by block over :func:`diagonal_blocks` of A's structural pattern;
    blocks of size ≤ 3 by their adjugate, larger blocks by ``casadi.solve``."""
    A, b = ca.SX(A), ca.SX(b)
    n = A.shape[0]
    if A.shape != (n, n) or b.shape[0] != n:
        raise ValueError(f"structured_solve: A is {A.shape[0]}×{A.shape[1]}, b has {b.shape[0]} rows")
    x: list = [None] * n
    for block in diagonal_blocks(A.sparsity()):
        Ab, bb = A[block, block], b[block, :]
        xs = _adjugate_solve(Ab, bb) if len(block) <= 3 else ca.vertsplit(ca.solve(Ab, bb), 1)
        for i, v in zip(block, xs):
            x[i] = v
    return ca.vertcat(*x)


def sparse_cholesky(H: ca.SX, pd_tol: ca.SX | float = 0.0) -> tuple[list[int], dict, ca.SX]:
    """Unrolled Cholesky P H Pᵀ = L Lᵀ of a symmetric SX matrix over its structural pattern.

    Returns (order, L, positive_definite): ``order`` the AMD permutation (row k of the factor is
    row order[k] of H), ``L`` a dict {(i, j): SX} of the structurally nonzero entries of L in
    permuted indices (i ≥ j; fill-in included) and ``positive_definite`` the SX flag "every
    pivot > pd_tol". A non-positive pivot is replaced by 1 (no NaN from its square root);
    the factor is then not H's and may overflow — the flag says not to use it."""
    n = H.shape[0]
    sp = H.sparsity()
    order = list(sp.amd()) if sp.nnz() < n * n else list(range(n))
    pos = {r: k for k, r in enumerate(order)}
    entries: dict[tuple[int, int], ca.SX] = {}
    rows, colind = sp.row(), sp.colind()
    for j in range(n):  # lower triangle of the permuted matrix
        for k in range(colind[j], colind[j + 1]):
            i = rows[k]
            a, c = pos[i], pos[j]
            if a >= c:
                entries[(a, c)] = H[i, j]
    L: dict[tuple[int, int], ca.SX] = {}
    cols: list[list[int]] = [[] for _ in range(n)]  # cols[i]: the k < i with L[i, k] ≠ 0
    pd = ca.SX(1)
    for j in range(n):
        s = entries.get((j, j), ca.SX(0))
        for k in cols[j]:
            s = s - L[(j, k)] * L[(j, k)]
        ok = s > pd_tol
        pd = ca.logic_and(pd, ok)
        Ljj = ca.sqrt(ca.if_else(ok, s, 1))
        L[(j, j)] = Ljj
        cj = set(cols[j])
        for i in range(j + 1, n):
            common = [k for k in cols[i] if k in cj]
            a = entries.get((i, j))
            if a is None and not common:
                continue  # structural zero, no fill-in
            s = a if a is not None else ca.SX(0)
            for k in common:
                s = s - L[(i, k)] * L[(j, k)]
            L[(i, j)] = s / Ljj
            cols[i].append(j)
    return order, L, pd


def cholesky_solve(order: list[int], L: dict, b: ca.SX) -> ca.SX:
    """x = H⁻¹ b from the factor of :func:`sparse_cholesky` (two unrolled triangular solves)."""
    n = len(order)
    below: list[list[int]] = [[] for _ in range(n)]  # below[j]: the i > j with L[i, j] ≠ 0
    left: list[list[int]] = [[] for _ in range(n)]   # left[i]: the k < i with L[i, k] ≠ 0
    for (i, j) in L:
        if i > j:
            below[j].append(i)
            left[i].append(j)
    y: list = [None] * n
    for i in range(n):  # L y = P b
        acc = b[order[i]]
        for k in left[i]:
            acc = acc - L[(i, k)] * y[k]
        y[i] = acc / L[(i, i)]
    z: list = [None] * n
    for i in reversed(range(n)):  # Lᵀ z = y
        acc = y[i]
        for k in below[i]:
            acc = acc - L[(k, i)] * z[k]
        z[i] = acc / L[(i, i)]
    x: list = [None] * n
    for k, r in enumerate(order):  # x = Pᵀ z
        x[r] = z[k]
    return ca.vertcat(*x)
