"""The velocity terms of the e2 equation and the share of the decrease they take (docs/robot_level.md, 9).

With e3 = B L + a(q, dq_d, t) - ddq_d, joint j's e2 equation is e2_j' = b_j u0_j + e3_j + w_j + v_j
with the velocity term v = a(q, dq, t) - a(q, dq_d, t), |v_j| <= sum_i G_ji |e2_i| on the region
(G of :func:`.model_enclosure.velocity_bound`).  On the region of section norms rho_i <= rho^_i,
|e2_i| <= rho^_i Y_i with Y = w1 |x1| + w2 |x2| of homogeneous degree 1
(:func:`.joint_proof.velocity_weights`).  W = sum_j l_j V_j (l_j = lambda_j s_j) gains at most

    sum_j l_j |dV_j/dx2| sum_i G_ji rho^_i Y_i.

The joint proof gives, box by box (its proven boxes cover the section; by homogeneity their cones
cover the state space), Phi_j <= w rho^(m-1) < 0, |dV_j/dx2| <= H rho^(m-2), Y_j <= Y rho, and the
maxima over its boxes psi_j = max Y H / |w|, psiD_j = max H^((m-1)/(m-2)) / |w|, psiY_j = max
Y^(m-1) / |w| (:class:`.joint_proof._VelocityRatios`).  The diagonal term is at most
G_jj rho^_j psi_j |Phi_j| l_j.  A cross term (j, i), i != j, splits by Young's inequality
(theta = (m-2)/(m-1), any e_ji > 0):
|dV_j/dx2| Y_i <= theta e_ji |dV_j/dx2|^((m-1)/(m-2)) + (1 - theta) e_ji^(-(m-2)) Y_i^(m-1),
the first part at most theta e_ji psiD_j |Phi_j| and the second (1 - theta) e_ji^(-(m-2)) psiY_i |Phi_i|.
Collecting per joint, W' <= sum_j l_j (1 - r_j) Phi_j with

    r_j = G_jj rho^_j psi_j + theta psiD_j sum_{i != j} G_ji rho^_i e_ji
          + (1 - theta) psiY_j sum_{i != j} (l_i / l_j) G_ij rho^_j e_ij^(-(m-2)),

so with every r_j < 1 the decrease holds with the rates kappa_j (1 - r_j).  e_ji balances the two
parts (theta e psiD_j = (l_j / l_i) (1 - theta) e^(-(m-2)) psiY_i); any positive value is valid.
:func:`velocity_shares` computes every r_j in exact rational arithmetic from the upper bounds.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

#: where the velocity terms of the plant go: differentiated into delta (the first, the default) or kept in e2
VELOCITY_TERMS = ("delta", "e2")
#: the largest share r_j of a joint's decrease the velocity terms may take (the rate keeps 1 - r_j)
SHARE_MAX = Fraction(1, 2)


def _split(lj, li, psi_d, psi_y, m: int) -> Fraction:
    """e_ji balancing the two parts of the cross term (j, i) (a positive float, taken exactly)."""
    theta = (m - 2) / (m - 1)
    if psi_d <= 0 or psi_y <= 0:
        return Fraction(1)
    e = (float(lj) / float(li) * (1 - theta) * psi_y / (theta * psi_d)) ** (1.0 / (m - 1))
    return Fraction(e) if e > 0 and e < float("inf") else Fraction(1)


def velocity_shares(lam_s: Sequence[Fraction], ratios: Sequence[tuple], rho: Sequence[float], G, m: int) -> list:
    """r_j (exact Fractions) of the module docstring; ratios[j] = (psi_j, psiD_j, psiY_j) of joint j's
    proof, rho the section-norm bounds of the region, G (n x n) the velocity coefficient bounds."""
    n = len(lam_s)
    theta = Fraction(m - 2, m - 1)
    lam = [Fraction(v) for v in lam_s]
    psi, psi_d, psi_y = ([Fraction(float(r[k])) for r in ratios] for k in range(3))
    r = [Fraction(float(v)) for v in rho]
    g = [[Fraction(float(G[j][i])) for i in range(n)] for j in range(n)]
    eps = [[_split(lam[j], lam[i], psi_d[j], psi_y[i], m) if i != j else None for i in range(n)] for j in range(n)]
    shares = []
    for j in range(n):
        own = g[j][j] * r[j] * psi[j]
        out = theta * psi_d[j] * sum((g[j][i] * r[i] * eps[j][i] for i in range(n) if i != j), Fraction(0))
        back = (1 - theta) * psi_y[j] * sum((lam[i] / lam[j] * g[i][j] * r[j] / eps[i][j] ** (m - 2)
                                             for i in range(n) if i != j), Fraction(0))
        shares.append(own + out + back)
    return shares


def adjusted_rates(kappas: Sequence[float], shares) -> list:
    """kappa_j (1 - r_j), shaded down by 1e-12 (shares None: the rates unchanged)."""
    if shares is None:
        return list(kappas)
    return [float(k) * float(1 - r) * (1 - 1e-12) for k, r in zip(kappas, shares)]
