"""The small-gain condition that couples the joints (docs/robot_level.md, section 4).

Find lambda_j > 0 (weights of W = sum lambda_j V_j) and eps_ji > 0 (Young's split of the cross
term of w_j through joint i) with, for every joint j,

    alpha_j^(m-2) eta_j <= Gamma_j,
    alpha_j = theta sum_{i != j} beta_ji eps_ji,
    eta_j = ((1 - theta) / lambda_j) sum_{i != j} lambda_i beta_ij eps_ij^(-(m-2)),   theta = (m-2)/(m-1).

In log lambda and log eps both sums are log-sum-exp of affine functions, so the largest uniform
log-margin mu is a convex program (cvxpy); its numbers are rounded to exact rationals (their
binary values) and the inequalities are then **checked exactly** (rational arithmetic, integer
powers).  Only the exact check makes the condition hold.  A row without coupling (beta_ji = 0 for
every i) puts no constraint on joint j (alpha_j = 0; any eta is covered by rescaling V_j).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import List, Optional

import numpy as np


@dataclass
class SmallGain:
    """Outcome of :func:`small_gain`.

    holds: the exact check passed; lam, eps: the exact weights and splits (eps[j][i] for the pair
    (j, i)); alpha, eta: the exact constants each joint must carry; margin: the numerical log-margin
    mu (negative: the capacities fall short by the factor exp(-mu) for the worst joint); ratios:
    alpha_j^(m-2) eta_j / Gamma_j per joint (exact values as floats; <= 1 where the joint is covered).
    """

    holds: bool
    lam: List[Fraction] = field(default_factory=list)
    eps: List[List[Optional[Fraction]]] = field(default_factory=list)
    alpha: List[Fraction] = field(default_factory=list)
    eta: List[Fraction] = field(default_factory=list)
    margin: float = float("nan")
    ratios: List[float] = field(default_factory=list)
    reason: str = ""


def exact_constants(beta, lam, eps, m: int):
    """(alpha_j, eta_j) per joint, exact, from exact beta (n x n), lambda (n), eps (n x n, None = unused)."""
    n = len(lam)
    theta = Fraction(m - 2, m - 1)
    alpha, eta = [], []
    for j in range(n):
        alpha.append(theta * sum((beta[j][i] * eps[j][i] for i in range(n) if i != j and beta[j][i] > 0),
                                 Fraction(0)))
        eta.append((1 - theta) / lam[j] * sum((lam[i] * beta[i][j] / eps[i][j] ** (m - 2)
                                               for i in range(n) if i != j and beta[i][j] > 0), Fraction(0)))
    return alpha, eta


def _solve_logs(beta: np.ndarray, gamma: np.ndarray, m: int):
    """(mu, log lambda, log eps) of the convex program, or None when cvxpy fails."""
    import cvxpy as cp

    n = len(gamma)
    theta = (m - 2) / (m - 1)
    log_lam, a, mu = cp.Variable(n), cp.Variable((n, n)), cp.Variable()
    cons = [log_lam[0] == 0, cp.abs(log_lam) <= 60, cp.abs(a) <= 60]
    for j in range(n):
        rows = [i for i in range(n) if i != j and beta[j, i] > 0]
        cols = [i for i in range(n) if i != j and beta[i, j] > 0]
        if not rows or not cols:
            continue
        la = cp.log_sum_exp(cp.hstack([math.log(theta * beta[j, i]) + a[j, i] for i in rows]))
        le = cp.log_sum_exp(cp.hstack([math.log((1 - theta) * beta[i, j]) + log_lam[i] - log_lam[j]
                                       - (m - 2) * a[i, j] for i in cols]))
        cons.append((m - 2) * la + le <= math.log(gamma[j]) - mu)
    prob = cp.Problem(cp.Maximize(mu), cons + [mu <= 50])
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return None
    if mu.value is None:
        return None
    return float(mu.value), np.asarray(log_lam.value, float), np.asarray(a.value, float)


def small_gain(beta, gamma, m: int) -> SmallGain:
    """Decide the condition for exact (or float, taken exactly) beta (n x n) and capacities gamma (n)."""
    n = len(gamma)
    B = [[Fraction(beta[j][i]) if i != j else Fraction(0) for i in range(n)] for j in range(n)]
    G = [Fraction(g) for g in gamma]
    if any(g <= 0 for g in G):
        return SmallGain(False, reason="a joint has no positive capacity Gamma")
    if all(B[j][i] == 0 for j in range(n) for i in range(n)):
        one = Fraction(1)
        return SmallGain(True, [one] * n, [[None] * n for _ in range(n)], [Fraction(0)] * n, [Fraction(0)] * n,
                         float("inf"), [0.0] * n, "no coupling: every off-diagonal bound is zero")
    sol = _solve_logs(np.array([[float(b) for b in row] for row in B]), np.array([float(g) for g in G]), m)
    if sol is None:
        return SmallGain(False, reason="the convex program for the weights did not solve")
    mu, log_lam, a = sol
    lam = [Fraction(math.exp(v)) for v in log_lam]
    eps = [[Fraction(math.exp(a[j, i])) if (i != j and B[j][i] > 0) else None for i in range(n)] for j in range(n)]
    alpha, eta = exact_constants(B, lam, eps, m)
    ratios = [float(alpha[j] ** (m - 2) * eta[j] / G[j]) for j in range(n)]
    holds = all(alpha[j] ** (m - 2) * eta[j] <= G[j] for j in range(n))
    worst = int(np.argmax(ratios))
    reason = ("holds (exact rational check of every joint)" if holds else
              f"fails: joint {worst + 1} needs alpha^(m-2) eta = {ratios[worst]:.3g} x its capacity "
              f"(numerical log-margin {mu:.3g}: the capacities fall short by a factor {math.exp(-mu):.3g}, "
              f"or the couplings must shrink by {math.exp(-mu / (m - 1)):.3g})")
    return SmallGain(holds, lam, eps, alpha, eta, mu, ratios, reason)
