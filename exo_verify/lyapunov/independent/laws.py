"""The closed-loop error systems (14) and (23) of the paper, typed again from the paper for the checker.

This is deliberately a second transcription: the prover builds its fields from
:mod:`exo_verify.controllers`, the checker from the equations below, so that a slip in one is not
repeated in the other.  Coordinates z = (e1, e2, e3) for DIC, z = (e1, psi, e3) for 3-STA, with
``[x]^r`` = sign(x)|x|^r:

* DIC, eq. (23): e1' = e2,  e2' = -k1 [e1]^(1/3) - k2 [e2]^(1/2) + e3,  e3' = -k3 s + d,
  s = sign(e1).
* 3-STA, eq. (14) with psi = e2 + k2 [e1]^(2/3) (eq. 11): e1' = e2, e2' = -k1 [psi]^(1/2) + e3,
  e3' = -k3 s + d, s = sign(psi), and psi' = e2' + (2/3) k2 |e1|^(-1/3) e1'.

d = df/dt, |d| <= Delta.  Each field is written in the magnitudes x = (|e1|^(1/3), |z2|^(1/2), |e3|)
of one orthant (signs ``sigma``), where every fractional power above is a power of x:
[e1]^(1/3) = sigma1 x1, [e1]^(2/3) = sigma1 x1^2, |e1|^(-1/3) = 1/x1, [z2]^(1/2) = sigma2 x2.
"""

from __future__ import annotations

import sympy as sp

#: weights of the homogeneity (e1, z2, e3) -> (3, 2, 1): z_j = sigma_j x_j^w_j
WEIGHTS = (3, 2, 1)
#: the coordinate whose sign switches the integral state: e1 for DIC, psi for 3-STA
SWITCHING = {"dic": 0, "3sta": 1}


def orthant_field(controller: str, gains, sigma, x, s, d) -> list:
    """[z1', z2', z3'] in the orthant ``sigma`` (3 values +-1) as SymPy expressions of the magnitudes
    ``x`` (3 positive symbols), the switching sign ``s`` and the disturbance rate ``d``; ``gains``
    maps k1, k2, k3 to exact SymPy rationals."""
    k1, k2, k3 = gains["k1"], gains["k2"], gains["k3"]
    s1, s2, s3 = sigma
    x1, x2, x3 = x
    e3 = s3 * x3
    e3dot = -k3 * s + d
    if controller == "dic":
        e2 = s2 * x2 ** 2
        return [e2, -k1 * s1 * x1 - k2 * s2 * x2 + e3, e3dot]
    if controller == "3sta":
        psi_half = s2 * x2                       # [psi]^(1/2)
        e2 = s2 * x2 ** 2 - k2 * s1 * x1 ** 2    # psi - k2 [e1]^(2/3)
        e2dot = -k1 * psi_half + e3
        psidot = e2dot + sp.Rational(2, 3) * k2 * e2 / x1
        return [e2, psidot, e3dot]
    raise ValueError(f"no error system for controller {controller!r}")
