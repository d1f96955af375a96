"""Per-term values of the robot-level condition at sample points (CasADi; for the search only).

``robot_rates(x[3], k[3], s) -> (T, N0, N1, G, D, U)`` at sampling coordinates
x = (sgn(e1)|e1|^(1/3), sgn(x2)|x2|^(1/2), e3): for every term T_i of the family, its value, its
V-dot along the error system split as N0 + b N1 (b the control coefficient, d = 0), G = dT/de3
(the coefficient of d = df/dt) and D = dT/dx2; U is the law's feedback u0 (one value).  The field is
:func:`exo_verify.lyapunov.closed_loop.field_expr` with the symbol b; V-dot is derived by CasADi.
Samples only search: nothing proven rests on these values.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...controllers import get_law
from ..candidates import terms_expr, x_to_z
from ..closed_loop import field_expr, physical_errors

_CACHE: dict = {}


def robot_rates_function(controller: str, terms) -> ca.Function:
    """The function of the module docstring (cached per controller and term list)."""
    key = (controller, tuple(terms))
    if key in _CACHE:
        return _CACHE[key]
    x, k, s = ca.SX.sym("x", 3), ca.SX.sym("k", 3), ca.SX.sym("s")
    z, d, b = ca.SX.sym("z", 3), ca.SX.sym("d"), ca.SX.sym("b")
    T = terms_expr(terms, z)
    J = ca.jacobian(T, z)
    tdot = ca.mtimes(J, field_expr(controller, z, k, s, d, b))
    G = ca.jacobian(tdot, d)
    nominal = ca.substitute(tdot, d, 0)
    N1 = ca.jacobian(nominal, b)
    N0 = ca.substitute(nominal, b, 0)
    e1, e2, _ = physical_errors(controller, z, k)
    U = get_law(controller).feedback(e1, e2, {"k1": k[0], "k2": k[1], "k3": k[2]})
    zx = x_to_z(controller, x)
    outs = [ca.substitute(e, z, zx) for e in (T, N0, N1, G, J[:, 1], U)]
    f = ca.Function("robot_rates", [x, k, s], outs, ["x", "k", "s"], ["T", "N0", "N1", "G", "D", "U"])
    _CACHE[key] = f
    return f


def evaluate(f: ca.Function, X: np.ndarray, k, s=1.0) -> tuple:
    """(T, N0, N1, G, D) each (P, n_terms) and U (P,) at points X (P, 3) in x coordinates, with the
    switching sign value s (a number or one per point; the search samples the side s = +1)."""
    F = f.map(X.shape[0])
    s = np.broadcast_to(np.asarray(s, float), (X.shape[0],)).reshape(1, -1)
    out = F(X.T, np.tile(np.asarray(k, float).reshape(3, 1), (1, X.shape[0])), s)
    T, N0, N1, G, D, U = (np.array(v) for v in out)
    return T.T, N0.T, N1.T, G.T, D.T, U.ravel()
