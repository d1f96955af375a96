"""Symbolic linear algebra of the model: the solve of the forward dynamics.

The mass matrix M(q) is symmetric positive definite, so M x = b is solved by its LDL^T
factorisation (L unit lower triangular, D diagonal and positive), without pivoting and without
square roots:

    D_j    = M_jj - sum_{k<j} L_jk^2 D_k
    L_ij   = (M_ij - sum_{k<j} L_ik L_jk D_k) / D_j              (i > j)
    L y = b,   then   L^T x = y / D   (forward, then back substitution).

For a symmetric positive definite matrix this is backward stable without pivoting (the D_j are
the ratios of consecutive leading principal minors, all positive).  It needs about n^3/6 + 2 n^2
operations where CasADi's generic symbolic ``solve`` (a QR factorisation with square roots) needs
several times that: for the shipped 5-joint arm the forward dynamics drops from 1,969 to 1,576
instructions after common subexpressions (with the parameters symbolic).
"""

from __future__ import annotations

import casadi as ca


def spd_solve(M, b):
    """x with M x = b for a symmetric positive definite M (n x n) and b (n,), as CasADi expressions.

    Only the lower triangle of ``M`` is read.  Works for SX and MX (and DM) alike.
    """
    n = M.shape[0]
    L = [[None] * n for _ in range(n)]
    D = [None] * n
    for j in range(n):
        D[j] = M[j, j] - _sum(L[j][k] * L[j][k] * D[k] for k in range(j))
        for i in range(j + 1, n):
            L[i][j] = (M[i, j] - _sum(L[i][k] * L[j][k] * D[k] for k in range(j))) / D[j]
    y = [None] * n
    for i in range(n):
        y[i] = b[i] - _sum(L[i][k] * y[k] for k in range(i))
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = y[i] / D[i] - _sum(L[k][i] * x[k] for k in range(i + 1, n))
    return ca.vertcat(*x)


def _sum(terms):
    out = None
    for t in terms:
        out = t if out is None else out + t
    return 0 if out is None else out
