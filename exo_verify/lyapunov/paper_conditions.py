"""The paper's gain conditions (17)-(19) (3-STA) and (26)-(28) (DIC) as CasADi expressions.

Each condition is a named margin ``g(w, alpha; k, Delta)`` that must be > 0.  The free
Lyapunov coefficients (paper names, with the signs as printed in (15)/(24)) and the free
alphas are searched by IPOPT to maximise the smallest margin of the evaluable conditions.

Symbols the source uses but never defines make a condition "not evaluable: undefined in
the source" - never "passed":

* 3-STA: beta(lambda, alpha), lambda, lambda_1, lambda_2, theta(alpha) (printed as
  vartheta), nu(alpha_1) (18)-(19).  The evaluable necessary parts of those lines (e.g.
  "> theta(alpha_2) > 0" needs its left side > 0) are checked as such.
* DIC: phi(alpha) in (27).  nu(alpha) and tau are defined in (28) and are evaluated.

Readings chosen where the print is state dependent: (18)/(19) use l4bar and l6bar, which
contain sign(psi), sign(e3) and d f/dt (16); they must hold for every state, so the worst
case over sign values and |d f/dt| <= Delta is used: |l4bar| <= |w12| + 2|w13|(k3 + Delta),
l6bar in [4 w3 (k3 - Delta), 4 w3 (k3 + Delta)].

A "fail" means IPOPT found no coefficients for which all evaluable conditions hold; since
the paper's conditions are a conjunction this settles the whole set up to the local
search.  A "pass" of the evaluable part never makes the set "passed" while a symbol is
undefined.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List

import casadi as ca
import numpy as np

VARS = {"dic": ["w1", "w2", "w3", "w13", "w23", "alpha"],
        "3sta": ["w1", "w12", "w2", "w13", "w23", "w3", "alpha1", "alpha2"]}

NOT_EVALUABLE = {
    "3sta": [("(18b) theta >= beta(lambda, alpha1)", "beta, lambda, theta"),
             ("(18c) right part: ... > nu(alpha1) > 0", "nu(alpha1)"),
             ("(19b) theta(alpha2) >= max(beta(lambda1, alpha2), beta(lambda2, alpha2))",
              "theta, beta, lambda1, lambda2")],
    "dic": [("(27c) phi(alpha) < nu(alpha)", "phi(alpha)")],
}


def condition_expressions(controller: str):
    """(symbols vector v, k[3], delta, {name: margin expression})."""
    names = VARS[controller]
    v = ca.SX.sym("v", len(names))
    s = {n: v[i] for i, n in enumerate(names)}
    k, delta = ca.SX.sym("k", 3), ca.SX.sym("delta")
    k1, k2, k3 = k[0], k[1], k[2]
    c = {}
    if controller == "dic":
        w1, w2, w3, w13, w23, al = (s[n] for n in names)
        lhs26 = 27 * w13 ** 4 * w2 / (64 * w1 ** 3)
        c["(26a) 0 < 27 w13^4 w2 / (64 w1^3)"] = lhs26
        c["(26b) 27 w13^4 w2/(64 w1^3) < 4 w2 w3 - w23^2"] = 4 * w2 * w3 - w23 ** 2 - lhs26
        c["(26c) w1 > 0"], c["(26c) w2 > 0"], c["(26c) w13 > 0"] = w1, w2, w13
        c["(27a) k3 > 0"], c["(27a) w23 > 0"] = k3, w23
        c["(27b) k3 > Delta (sqrt defined)"] = k3 - delta
        q12 = 2 * w2 * k1 - 4.0 / 3.0 * w1
        root = ca.sqrt(32 * ca.fabs(q12) ** 3 / (27 * w13 * ca.fmax(k3 - delta, 1e-12)))
        c["(27b) alpha < 2 w2/w23 - sqrt(32|q12|^3/(27 w13 (k3-Delta)))/(w23 k2)"] = \
            2 * w2 / w23 - root / (w23 * k2) - al
        den = 27 * w13 * (k3 - delta) * (2 * w2 * k2 - w23 * al) ** 2 - 32 * ca.fabs(q12) ** 3
        c["(28) tau >= 0 (nu(alpha) defined)"] = den
        return v, k, delta, c
    w1, w12, w2, w13, w23, w3, a1, a2 = (s[n] for n in names)
    l1 = 4 * w1 / 3 - 4 * k2 * w12 / 3 + 4 * w2 * k2 ** 2 / 3
    l4 = ca.fabs(w12) + 2 * ca.fabs(w13) * (k3 + delta)
    l6max = 4 * ca.fabs(w3) * (k3 + delta)
    c["(17a) w1 > 0"] = w1
    c["(17b) w1 w2 > w12^2/4"] = w1 * w2 - w12 ** 2 / 4
    c["(17c) third minor > 0"] = (w1 * (w2 * w3 - w23 ** 2 / 4) + w12 / 2 * (-w12 * w3 / 2 + w13 * w23 / 4)
                                  + w13 / 2 * (w12 * w23 / 4 - w2 * w13 / 2))
    c["(18a) w23 - l6bar > 0 (sqrt defined)"] = w23 - l6max
    c["(18a) l1 k1^2 w12 - k1 w12 - sqrt(4 l4bar^3/(9 (w23 - l6bar))) > alpha1"] = \
        l1 * k1 ** 2 * w12 - k1 * w12 - ca.sqrt(4 * l4 ** 3 / (9 * ca.fmax(w23 - l6max, 1e-12))) - a1
    c["(18a) alpha1 > 0"] = a1
    c["(18c) left part > 0"] = (2 * k1 ** 2 * w2 * w23 - a2) / (k1 ** 3 * w23 * w12)
    c["(19a) 2 k1^2 w2 w23 > alpha2"] = 2 * k1 ** 2 * w2 * w23 - a2
    c["(19a) alpha2 > 0"] = a2
    inner = l1 * k1 - a1 / (k1 * w12)
    c["(19c) left part > 0 (> theta(alpha2) > 0)"] = (w23 - l6max - 4 * l4 ** 3 / (27 * inner ** 2)) / (k1 * w12) ** 2
    return v, k, delta, c


@dataclass
class PaperConditions:
    """Result of the paper-condition search for one joint."""

    status: str                      # "fail" | "not evaluable" | "pass"
    smallest_margin: float           # of the evaluable conditions, at the best coefficients found
    margins: Dict[str, float]
    not_evaluable: List[tuple]       # (condition, undefined symbols)
    coefficients: Dict[str, float] = field(default_factory=dict)

    def summary(self) -> str:
        if self.status == "fail":
            worst = min(self.margins, key=self.margins.get)
            return f"fail (best margin {self.smallest_margin:.3g} at {worst})"
        if self.status == "not evaluable":
            und = ", ".join(sorted({s for _, sy in self.not_evaluable for s in sy.split(", ")}))
            return (f"not evaluable: {und} undefined in the source "
                    f"(evaluable part passes, margin {self.smallest_margin:.3g})")
        return f"pass (margin {self.smallest_margin:.3g})"


_SOLVERS = {}


def _solver(controller: str):
    if controller in _SOLVERS:
        return _SOLVERS[controller]
    v, k, delta, c = condition_expressions(controller)
    t = ca.SX.sym("t")
    g = ca.vertcat(*[e - t for e in c.values()])
    nlp = {"x": ca.vertcat(v, t), "p": ca.vertcat(k, delta), "f": -t, "g": g}
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.max_iter": 300, "ipopt.sb": "yes",
            "show_eval_warnings": False, "calc_lam_p": False, "calc_lam_x": False}
    S = ca.nlpsol(f"paper_{'dic' if controller == 'dic' else 'sta'}", "ipopt", nlp, opts)
    F = ca.Function("margins", [v, k, delta], [ca.vertcat(*c.values())])
    _SOLVERS[controller] = (S, F, list(c), v.numel())
    return _SOLVERS[controller]


def evaluate(controller: str, gains: dict, delta: float, n_starts: int = 6, seed: int = 0) -> PaperConditions:
    """Maximise the smallest margin of the evaluable conditions over coefficients and alphas.

    Coefficients are bounded to [-10, 10] (the conditions are about signs; the bound only
    normalises), alphas to [0, 100] (a leading 'alpha > 0' condition covers strictness).
    """
    S, F, names, nv = _solver(controller)
    p = [gains["k1"], gains["k2"], gains["k3"], delta]
    lb = [-10.0] * nv + [-1e3]
    ub = [10.0] * nv + [1e3]
    for i, n in enumerate(VARS[controller]):
        if n.startswith("alpha"):
            lb[i], ub[i] = (0.0, 100.0) if controller == "3sta" else (-100.0, 100.0)
    rng = np.random.default_rng(seed)
    best, best_x = -np.inf, None
    for _ in range(n_starts):
        x0 = list(rng.uniform(0.1, 2.0, nv)) + [0.0]
        try:
            r = S(x0=x0, p=p, lbx=lb, ubx=ub, lbg=0.0, ubg=np.inf)
        except RuntimeError:
            continue
        x = np.array(r["x"]).ravel()[:nv]
        m = np.array(F(x, p[:3], delta)).ravel()
        if np.all(np.isfinite(m)) and m.min() > best:
            best, best_x = float(m.min()), x
    if best_x is None:
        best, margins = -np.inf, {n: -np.inf for n in names}
    else:
        margins = dict(zip(names, np.array(F(best_x, p[:3], delta)).ravel().tolist()))
    und = NOT_EVALUABLE[controller]
    status = "fail" if not best > 0 else ("not evaluable" if und else "pass")
    coeffs = dict(zip(VARS[controller], best_x.tolist())) if best_x is not None else {}
    return PaperConditions(status, best, margins, und, coeffs)
