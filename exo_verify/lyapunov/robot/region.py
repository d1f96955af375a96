"""The region the closed loop stays in, as a function of the level c of W (docs/robot_level.md, 5).

W = sum_j lambda_j s_j V_j.  A point with W <= c has, for each joint, V_j <= c / (lambda_j s_j),
so its section norm rho_j (z = D_rho z~ with z~ on joint j's section, the box of x half-widths
(a1, a2, a3)) is at most (c / (lambda_j s_j v_min_j))^(1/m); then |e1| <= (a1 rho)^3,
|x2| <= (a2 rho)^2, |e3| <= a3 rho.  :func:`box_from_rho` turns this into the box of errors,
integral coordinates and feedback that the model bounds must cover.  Every float in it is an upper bound
checked in exact rational arithmetic (a region that is too small would void the proof).
:func:`largest_level` finds the largest c for which a monotone check holds (bisection in log c
until the bracket is within a relative tolerance, at most a fixed number of steps: deterministic).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Callable, Sequence

import numpy as np

#: checks of :func:`largest_level` after the first (each a model-bound evaluation), its growth factor
#: and the bracket ratio hi / lo at which the bisection stops (1.1 in c is about 1.05 in e1 ~ c^(1/2))
LEVEL_STEPS, LEVEL_GROWTH, LEVEL_TOLERANCE = 16, 1e4, 1.1


def root_upper(x, m: int) -> float:
    """The smallest float U (found by stepping) with U^m >= x, x >= 0 exact or float."""
    x = Fraction(x)
    if x <= 0:
        return 0.0
    u = float(x) ** (1.0 / m)
    while Fraction(u) ** m < x:
        u = float(np.nextafter(u, np.inf))
    return u


def _up(x) -> float:
    """A float >= the exact value x."""
    x = Fraction(x)
    f = float(x)
    return f if Fraction(f) >= x else float(np.nextafter(f, np.inf))


@dataclass(frozen=True)
class ErrorBox:
    """Per joint (arrays of shape (n,)): |e1| <= e1_max (rad), |x2| <= x2_max (e2 or psi, rad/s),
    |e2| <= e2_max (rad/s), |e3| <= e3_max (rad/s^2), |u0| <= u0_max (rad/s^2); rho the section norm."""

    rho: np.ndarray
    e1_max: np.ndarray
    x2_max: np.ndarray
    e2_max: np.ndarray
    e3_max: np.ndarray
    u0_max: np.ndarray


def box_from_rho(controller: str, gains: Sequence[dict], sections: Sequence, rho: Sequence[float]) -> ErrorBox:
    """The error box of section norms rho_j on sections of x half-widths sections[j] (upper bounds,
    checked exactly)."""
    n = len(rho)
    out = {k: np.zeros(n) for k in ("e1_max", "x2_max", "e2_max", "e3_max", "u0_max")}
    for j in range(n):
        r, g = Fraction(rho[j]), gains[j]
        a1, a2, a3 = (Fraction(float(v)) for v in sections[j])
        e1, x2, e3 = (a1 * r) ** 3, (a2 * r) ** 2, a3 * r
        e1u = _up(e1)
        if controller == "dic":
            e2 = x2
            u0 = Fraction(g["k1"]) * Fraction(root_upper(e1u, 3)) + Fraction(g["k2"]) * Fraction(root_upper(_up(e2), 2))
        else:
            e2 = x2 + Fraction(g["k2"]) * Fraction(root_upper(Fraction(e1u) ** 2, 3))
            u0 = Fraction(g["k1"]) * Fraction(root_upper(_up(x2), 2))
        for key, val in (("e1_max", e1), ("x2_max", x2), ("e2_max", e2), ("e3_max", e3), ("u0_max", u0)):
            out[key][j] = _up(val)
    return ErrorBox(np.array([float(r) for r in rho]), **out)


def rho_of_level(c, lam_s: Sequence[Fraction], v_min: Sequence[float], m: int) -> list:
    """Upper bounds of the section norms of the points with W <= c (v_min: lower bounds of V_j on its section)."""
    return [root_upper(Fraction(c) / (Fraction(ls) * Fraction(vm)), m) for ls, vm in zip(lam_s, v_min)]


def largest_level(check: Callable[[float], bool], c_small: float, steps: int = LEVEL_STEPS,
                  grow: float = LEVEL_GROWTH, tolerance: float = LEVEL_TOLERANCE):
    """(largest c found with check(c) true, smallest c found false or None); check must be monotone.

    Starts at c_small (returns (None, c_small) when even that fails), grows by ``grow`` while the
    check holds, then bisects in log c until hi / lo <= ``tolerance``; at most ``steps`` checks after
    the first.
    """
    if not check(c_small):
        return None, c_small
    lo, hi, n = c_small, None, 0
    while hi is None and n < steps:
        cand = lo * grow
        n += 1
        if check(cand):
            lo = cand
        else:
            hi = cand
    while hi is not None and n < steps and hi > tolerance * lo:
        mid = float(np.sqrt(lo * hi))
        n += 1
        if check(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi
