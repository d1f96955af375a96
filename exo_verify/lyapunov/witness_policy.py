"""Homogeneous disturbance policies, their batch simulation in homogeneous time and their confirmation.

A policy is ``d = Delta * sign(g(e))`` with

    g(e) = a1 [e1]^(1/3) + a2 [e2]^(1/2) + a3 e3 (+ a4 [psi]^(1/2) for 3-STA) + c0,

``a`` on the unit sphere and c0 = 0 (homogeneous switching feedback), or a = 0 and c0 = +-1
(constant d = +-Delta).  Each term of g is homogeneous of degree 1 under the dilation
(L^3, L^2, L), so sign(g) is of degree 0 and the closed loop stays homogeneous of degree -1.

Time is the homogeneous time tau, dt = N(e) dtau, N(e) = max(|e1|^(1/3), |e2|^(1/2), |e3|): the
field in tau is of degree 0, so a fixed step in tau is the same relative resolution at every scale.

* :func:`batch_rates` -- many (policy, initial state) pairs at once: compiled CasADi RK4 in tau,
  the state dilated back to N = 1 after every chunk (exact by homogeneity) and log N accumulated,
  so the growth rate d(log N)/dtau is measured over long horizons without overflow.
* :func:`hom_norm`, :func:`dilate`, :func:`physical_policy`: the homogeneous norm, the dilation,
  and a policy written in z mapped to e = L z; :mod:`.witness_cycle` integrates one pair with error
  control in physical units.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..controllers import get_law, spow
from .closed_loop import physical_field

#: number of policy parameters: a1..a4, c0
NP = 5
#: homogeneity degree of each coordinate of h(e) = ([e1]^(1/3), [e2]^(1/2), e3, [psi]^(1/2)) under e -> L e
H_POWERS = (1.0 / 3.0, 0.5, 1.0, 0.5)
CONFIRM_METHOD = "DOP853"


def hom_norm(E) -> np.ndarray:
    """N(e) for one state (3,) or for columns of a (3, B) array."""
    E = np.asarray(E, float)
    return np.maximum(np.maximum(np.abs(E[0]) ** (1 / 3), np.sqrt(np.abs(E[1]))), np.abs(E[2]))


def dilate(E, lam) -> np.ndarray:
    """(lam^3 e1, lam^2 e2, lam e3): the homogeneous dilation (columns of E, lam per column)."""
    E = np.asarray(E, float)
    return np.array([E[0] * lam ** 3, E[1] * lam ** 2, E[2] * lam])


def g_expr(controller, e, k, p):
    law = get_law(controller)
    g = p[0] * spow(e[0], 1.0 / 3.0) + p[1] * spow(e[1], 0.5) + p[2] * e[2] + p[4]
    if controller == "3sta":
        g = g + p[3] * spow(law.switching(e[0], e[1], k), 0.5)
    return g


def _tau_field(controller, e, k, p, delta):
    law = get_law(controller)
    s = ca.sign(law.switching(e[0], e[1], k))
    d = delta * ca.sign(g_expr(controller, e, k, p))
    N = ca.fmax(ca.fmax(ca.fabs(e[0]) ** (1.0 / 3.0), ca.sqrt(ca.fabs(e[1]))), ca.fabs(e[2]))
    return N * ca.vertcat(*physical_field(controller, e, k, s, d))


_KERNELS = {}


def kernel(controller: str, chunk: int, batch: int) -> ca.Function:
    """Compiled ``chunk`` RK4 steps in tau for ``batch`` columns: (x[3,B], k[3], p[5,B], delta, h) -> x."""
    key = (controller, chunk, batch)
    if key in _KERNELS:
        return _KERNELS[key]
    x, kk, p = ca.SX.sym("x", 3), ca.SX.sym("k", 3), ca.SX.sym("p", NP)
    delta, h = ca.SX.sym("delta"), ca.SX.sym("h")
    k = {"k1": kk[0], "k2": kk[1], "k3": kk[2]}
    f = ca.Function("f", [x, kk, p, delta], [_tau_field(controller, x, k, p, delta)])
    k1 = f(x, kk, p, delta)
    k2 = f(x + h / 2 * k1, kk, p, delta)
    k3 = f(x + h / 2 * k2, kk, p, delta)
    k4 = f(x + h * k3, kk, p, delta)
    one = ca.Function("rk4", [x, kk, p, delta, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    fold = one.fold(chunk)
    ins = [ca.MX.sym(n, sz) for n, sz in (("x", 3), ("k", 3), ("p", NP), ("delta", 1), ("h", 1))]
    chunked = ca.Function("chunk", ins, [fold(ins[0], *[ca.repmat(a, 1, chunk) for a in ins[1:]])])
    mapped = chunked.map(batch)
    mins = [ca.MX.sym("x", 3, batch), ca.MX.sym("k", 3), ca.MX.sym("p", NP, batch), ca.MX.sym("delta"),
            ca.MX.sym("h")]
    out = mapped(mins[0], ca.repmat(mins[1], 1, batch), mins[2], ca.repmat(mins[3], 1, batch),
                 ca.repmat(mins[4], 1, batch))
    name = f"witness_{controller}_{chunk}_{batch}"
    fn = ca.Function(name, mins, [out], ["x", "k", "p", "delta", "h"], ["x_next"])
    try:
        from ..compile_cache import compile_functions
        fn = compile_functions([fn], name=name)[name]
    except Exception:  # no compiler: the CasADi virtual machine is slower but the same arithmetic
        pass
    _KERNELS[key] = fn
    return fn


BATCH, CHUNK = 128, 100


def batch_rates(controller: str, k, P: np.ndarray, X0: np.ndarray, delta: float, h: float,
                n_chunks: int, batch: int = BATCH):
    """Growth rates of log N per unit tau over the second half of ``n_chunks * CHUNK`` RK4 steps.

    P (5, n) policies, X0 (3, n) initial states (any scale; dilated to N = 1 first).  Returns
    (rates (n,), final states dilated to N = 1 (3, n)); a non-finite trajectory gets rate -inf.
    """
    n = P.shape[1]
    f = kernel(controller, CHUNK, batch)
    rates, finals = np.full(n, -np.inf), np.zeros((3, n))
    for s0 in range(0, n, batch):
        m = min(batch, n - s0)
        X = np.zeros((3, batch))
        X[0] = 1.0
        X[:, :m] = X0[:, s0:s0 + m]
        Pb = np.zeros((NP, batch))
        Pb[:, :m] = P[:, s0:s0 + m]
        X = dilate(X, 1.0 / hom_norm(X))
        logN = np.zeros((n_chunks + 1, batch))
        alive = np.ones(batch, bool)
        for c in range(n_chunks):
            X = np.array(f(X, np.asarray(k, float), Pb, delta, h))
            N = hom_norm(X)
            ok = np.isfinite(N) & (N > 0)
            alive &= ok
            N = np.where(ok, N, 1.0)
            logN[c + 1] = logN[c] + np.log(N)
            X = np.where(ok, dilate(X, 1.0 / N), np.array([[1.0], [0.0], [0.0]]))
        half = n_chunks // 2
        span = (n_chunks - half) * CHUNK * h
        r = (logN[-1] - logN[half]) / span
        rates[s0:s0 + m] = np.where(alive, r, -np.inf)[:m]
        finals[:, s0:s0 + m] = X[:, :m]
    return rates, finals


def physical_policy(controller: str, p, L: float) -> np.ndarray:
    """Policy parameters for e = L z from parameters ``p`` written in z (same sign of g, a renormalised)."""
    p = np.array(p, float)
    a = p[:4] * np.array([L ** -r for r in H_POWERS])
    if controller != "3sta":
        a[3] = 0.0
    na = np.linalg.norm(a)
    return np.concatenate([a / na if na > 0 else a, p[4:]])


def float_gs(controller, x, k, p):
    """(controller switching function, policy function g) at a float state (the package's laws)."""
    return float(get_law(controller).switching(x[0], x[1], k)), float(g_expr(controller, x, k, p))
