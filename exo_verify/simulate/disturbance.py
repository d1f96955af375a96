"""The external disturbance of eq. 31.

tau_dis(t, q, dq) = 0.15 dq + 0.1 q + [0.2 sin 3t, 0.1 cos 4t, 0.1 sin 3t, 0.1 cos 4t, 0.15 sin 4t]^T
(N m), applied as F_ext of eq. 1: M ddq + C dq + G + F_ext = tau.  The paper gives the
time-varying vector for its 5 joints; for a robot with another joint count the five
entries are repeated cyclically (stated in :data:`DESCRIPTION`).
"""

from __future__ import annotations

import casadi as ca

DESCRIPTION = ("eq. 31: tau_dis = 0.15 dq + 0.1 q + [0.2 sin 3t, 0.1 cos 4t, 0.1 sin 3t, 0.1 cos 4t, "
               "0.15 sin 4t] N m, applied as F_ext of eq. 1")


def _time_part(t, j: int):
    terms = (0.2 * ca.sin(3 * t), 0.1 * ca.cos(4 * t), 0.1 * ca.sin(3 * t),
             0.1 * ca.cos(4 * t), 0.15 * ca.sin(4 * t))
    return terms[j % 5]


def disturbance_expr(t, q, dq):
    """tau_dis of eq. 31 as a CasADi expression (N m), q, dq of shape (n, 1)."""
    n = q.shape[0]
    return 0.15 * dq + 0.1 * q + ca.vertcat(*[_time_part(t, j) for j in range(n)])


def disturbance_function(n: int = 5) -> ca.Function:
    """``tau_dis(t, q, dq) -> F_ext`` (N m, shape (n, 1)) of eq. 31."""
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", n)
    dq = ca.SX.sym("dq", n)
    return ca.Function("tau_dis", [t, q, dq], [disturbance_expr(t, q, dq)], ["t", "q", "dq"], ["F_ext"])
