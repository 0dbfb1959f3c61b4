"""Linear algebra on object arrays (AutoDiffXd), where numpy's LAPACK solvers do not apply:
the AutoDiffXd instance of SoilContactForce solves its implicit step with it."""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd


def value_of(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else x


def solve_generic(A, B):
    """X with A X = B by Gaussian elimination with partial pivoting, for object arrays (e.g. of
    AutoDiffXd), where numpy's LAPACK solvers do not apply. A: n x n, B: n or n x m."""
    A = [list(r) for r in np.asarray(A, dtype=object)]
    B = np.asarray(B, dtype=object)
    vec = B.ndim == 1
    B = [list(r) for r in (B.reshape(-1, 1) if vec else B)]
    n, m = len(A), len(B[0])
    for k in range(n):
        piv = max(range(k, n), key=lambda i: abs(value_of(A[i][k])))
        A[k], A[piv] = A[piv], A[k]
        B[k], B[piv] = B[piv], B[k]
        akk = A[k][k]
        for i in range(k + 1, n):
            if value_of(A[i][k]) == 0.0 and not isinstance(A[i][k], AutoDiffXd):
                continue
            f = A[i][k] / akk
            Ai, Ak = A[i], A[k]
            for j in range(k, n):
                Ai[j] = Ai[j] - f * Ak[j]
            Bi, Bk = B[i], B[k]
            for j in range(m):
                Bi[j] = Bi[j] - f * Bk[j]
    X = [[None] * m for _ in range(n)]
    for i in reversed(range(n)):
        for j in range(m):
            acc = B[i][j]
            for k in range(i + 1, n):
                acc = acc - A[i][k] * X[k][j]
            X[i][j] = acc / A[i][i]
    X = np.array(X, dtype=object)
    return X[:, 0] if vec else X
