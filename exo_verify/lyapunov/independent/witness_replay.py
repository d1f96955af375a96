"""Independent replay of a divergence certificate (exo_verify.lyapunov.witness_search.Witness.to_dict()).

The laws are typed again here, in physical coordinates (e1, e2, e3), ``[x]^r`` = sign(x)|x|^r:

* DIC:   e1' = e2,  e2' = -k1 [e1]^(1/3) - k2 [e2]^(1/2) + e3,  e3' = -k3 sign(e1) + d
* 3-STA: psi = e2 + k2 [e1]^(2/3),  e1' = e2,  e2' = -k1 [psi]^(1/2) + e3,  e3' = -k3 sign(psi) + d

with the recorded policy d = Delta sign(a1 [e1]^(1/3) + a2 [e2]^(1/2) + a3 e3 (+ a4 [psi]^(1/2))) or
d = +-Delta, in the homogeneous time tau (dt = N(e) dtau, N = max(|e1|^(1/3), |e2|^(1/2), |e3|)),
where the field commutes with the dilation D_L e = (L^3 e1, L^2 e2, L e3).

A certificate claims a cycle: from ``start`` on the unit section N = 1, after ``period_tau`` the
state is D_lambda(start) with lambda > 1, so it is again after every period, times lambda.  The
acceptance rule (docs/witness.md, every threshold fixed here; a dict cannot lower them):

1. the start lies on N = 1 (to 1e-9); at least 3 cycles and lambda > 1 are claimed;
2. the cycles are run one after the other (each from the end of the last, dilated back to N = 1)
   with RK45 and located switches (:mod:`.switched_ivp`) twice: at the coarse step-size control
   rtol 1e-8 and at the fine one rtol 1e-11;
3. both runs cross the same surfaces in the same order, at least twice the controller's own
   surface (e1 = 0 or psi = 0) in every cycle;
4. error bound of cycle j: E_j = |lambda_j(coarse) - lambda_j(fine)|, the same for the returned
   state; growth: lambda_j(fine) - 1 >= 10 max(E_j, 1e-9) in every cycle;
5. return: the state after each cycle, dilated to N = 1, is within 1e-3 (max norm) of the start,
   and its error bound is below 1e-3 too;
6. the claimed lambda is not above the smallest replayed lambda_j(fine) + E_j.

Nothing of the prover or of exo_verify.controllers is imported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

from .switched_ivp import METHOD, integrate

SECTION_TOL, MIN_CYCLES, MAX_CYCLES, MIN_CONTROLLER_SWITCHES = 1e-9, 3, 50, 2
ERROR_FACTOR, ERROR_FLOOR, RETURN_TOL = 10.0, 1e-9, 1e-3
#: (rtol, atol) of the coarse and the fine run; the budget of one cycle
COARSE, FINE = (1e-8, 1e-10), (1e-11, 1e-13)
MAX_SWITCHES_PER_CYCLE, MAX_EVALS_PER_CYCLE = 200, 300_000
OLD_FORMAT = ("the witness format is old (a trajectory over a horizon, not a divergence cycle): "
              "re-run `exo-verify bracket` to write the certificate again")


def _sp(x, r):
    return math.copysign(abs(x) ** r, x) if x != 0 else 0.0


def _norm(x) -> float:
    return max(abs(x[0]) ** (1 / 3), abs(x[1]) ** 0.5, abs(x[2]))


def _dilate(x, lam):
    return [x[0] * lam ** 3, x[1] * lam ** 2, x[2] * lam]


def _finite(name, v, positive=False, nonneg=False) -> float:
    if isinstance(v, bool):
        raise ValueError(f"witness field {name!r} is not a number: {v!r}")
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"witness field {name!r} is not a number: {v!r}") from None
    if not math.isfinite(v) or (positive and v <= 0) or (nonneg and v < 0):
        raise ValueError(f"witness field {name!r} out of range: {v!r}")
    return v


def _policy(c, pol) -> List[float]:
    if not isinstance(pol, dict) or "kind" not in pol:
        raise ValueError("witness field 'policy' must be a dict with a 'kind'")
    p = [0.0] * 5
    if pol["kind"] == "constant":
        sgn = pol.get("sign")
        if sgn not in (1, -1) or isinstance(sgn, bool):
            raise ValueError(f"witness field 'policy.sign' must be +1 or -1, not {sgn!r}")
        p[4] = float(sgn)
    elif pol["kind"] == "homogeneous switching feedback":
        a, n = pol.get("a"), 4 if c == "3sta" else 3
        if not isinstance(a, (list, tuple)) or len(a) != n:
            raise ValueError(f"witness field 'policy.a' must be a list of {n} numbers for {c}")
        p[:n] = [_finite("policy.a", v) for v in a]
        if not any(p[:4]):
            raise ValueError("witness field 'policy.a' is the zero vector")
    else:
        raise ValueError(f"witness field 'policy.kind' unknown: {pol['kind']!r}")
    return p


def _cycle(cyc):
    if not isinstance(cyc, dict):
        raise ValueError("witness field 'cycle' must be a dict")
    for key in ("start", "period_tau", "lambda", "cycles"):
        if key not in cyc:
            raise ValueError(f"witness field 'cycle.{key}' missing")
    x0 = cyc["start"]
    if not isinstance(x0, (list, tuple)) or len(x0) != 3:
        raise ValueError("witness field 'cycle.start' must be a list of 3 numbers")
    n = cyc["cycles"]
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_CYCLES:
        raise ValueError(f"witness field 'cycle.cycles' must be a whole number from 1 to {MAX_CYCLES}")
    return ([_finite("cycle.start", v) for v in x0], _finite("cycle.period_tau", cyc["period_tau"], positive=True),
            _finite("cycle.lambda", cyc["lambda"], positive=True), n)


def _parse(d):
    if not isinstance(d, dict):
        raise ValueError("witness: not a dict")
    if "cycle" not in d and "initial_state" in d:
        raise ValueError(OLD_FORMAT)
    for key in ("controller", "gains", "delta", "policy", "cycle"):
        if key not in d:
            raise ValueError(f"witness field {key!r} missing")
    c = d["controller"]
    if c not in ("dic", "3sta"):
        raise ValueError(f"witness field 'controller' must be 'dic' or '3sta', not {c!r}")
    g = d["gains"]
    if not isinstance(g, dict) or any(k not in g for k in ("k1", "k2", "k3")):
        raise ValueError("witness field 'gains' must hold k1, k2, k3")
    k = [_finite(f"gains.{n}", g[n], positive=True) for n in ("k1", "k2", "k3")]
    delta = _finite("delta", d["delta"], nonneg=True)
    return (c, k, delta, _policy(c, d["policy"])) + _cycle(d["cycle"])


def check_format(d: dict) -> None:
    """ValueError when ``d`` is not a well-formed witness (what :func:`replay_witness` would raise
    before any integration), so that a caller can refuse it before any work."""
    _parse(d)


def _functions(c, k, delta, p):
    k1, k2, k3 = k

    def psi(x):
        return x[1] + k2 * _sp(x[0], 2 / 3)

    def switching(x):
        return x[0] if c == "dic" else psi(x)

    def policy(x):
        g = p[0] * _sp(x[0], 1 / 3) + p[1] * _sp(x[1], 0.5) + p[2] * x[2] + p[4]
        return g + p[3] * _sp(psi(x), 0.5) if c == "3sta" else g

    def tau_field(x, signs):
        if c == "dic":
            e2dot = -k1 * _sp(x[0], 1 / 3) - k2 * _sp(x[1], 0.5) + x[2]
        else:
            e2dot = -k1 * _sp(psi(x), 0.5) + x[2]
        n = _norm(x)
        return [n * x[1], n * e2dot, n * (-k3 * signs[0] + delta * signs[1])]

    return switching, policy, tau_field


@dataclass
class CycleRun:
    """One run of the claimed cycles at one tolerance: per cycle lambda, returned state, surfaces crossed."""

    tol: tuple
    system: tuple
    period: float
    x: list
    signs: list
    lambdas: List[float] = field(default_factory=list)
    returns: List[list] = field(default_factory=list)
    crossings: List[list] = field(default_factory=list)

    @property
    def rtol(self) -> float:
        return self.tol[0]

    def advance(self) -> None:
        """One more period from the last one's end dilated to N = 1 (OverflowError: see integrate)."""
        tau_field, funcs = self.system
        y, self.signs, order, _ = integrate(tau_field, funcs, self.x, self.signs, self.period, *self.tol,
                                            MAX_SWITCHES_PER_CYCLE, MAX_EVALS_PER_CYCLE)
        lam = _norm(y)
        if not (math.isfinite(lam) and lam > 0):
            raise OverflowError("the state left the finite numbers")
        self.x = _dilate(y, 1.0 / lam)
        self.lambdas.append(lam)
        self.returns.append(self.x)
        self.crossings.append(order)


def start_run(c, k, delta, p, x0, T, tol) -> CycleRun:
    """A :class:`CycleRun` at ``tol`` = (rtol, atol) from ``x0``, no period run yet."""
    switching, policy, tau_field = _functions(c, k, delta, p)
    funcs = [switching, None if not any(p[:4]) else policy]
    signs = [1.0 if switching(x0) >= 0 else -1.0, 1.0 if policy(x0) >= 0 else -1.0]
    return CycleRun(tol, (tau_field, funcs), T, list(x0), signs)


@dataclass
class CycleReplay:
    """What the replay measured and the first rule that fails (None: the certificate is accepted)."""

    coarse: CycleRun
    fine: CycleRun
    errors: List[float] = field(default_factory=list)
    return_gaps: List[float] = field(default_factory=list)
    return_errors: List[float] = field(default_factory=list)
    problem: Optional[str] = None

    @property
    def ok(self) -> bool:
        return self.problem is None

    def measure(self, x0) -> None:
        """The error bound and the return of the last cycle of both runs."""
        co, fi = self.coarse, self.fine
        self.errors.append(abs(co.lambdas[-1] - fi.lambdas[-1]))
        self.return_gaps.append(_gap(fi.returns[-1], x0))
        self.return_errors.append(_gap(co.returns[-1], fi.returns[-1]))


def _gap(a, b) -> float:
    return max(abs(u - v) for u, v in zip(a, b))


def _cycle_problem(rep: CycleReplay) -> Optional[str]:
    """Rules 3-5 on the last cycle run."""
    co, fi, j = rep.coarse, rep.fine, len(rep.errors) - 1
    if co.crossings[j] != fi.crossings[j]:
        return f"cycle {j + 1}: the runs at rtol {co.rtol:g} and {fi.rtol:g} cross different surfaces"
    if fi.crossings[j].count(0) < MIN_CONTROLLER_SWITCHES:
        return (f"cycle {j + 1}: {fi.crossings[j].count(0)} crossings of the controller's surface "
                f"(>= {MIN_CONTROLLER_SWITCHES} needed): not a cycle")
    if fi.lambdas[j] - 1 < ERROR_FACTOR * max(rep.errors[j], ERROR_FLOOR):
        return (f"cycle {j + 1}: lambda - 1 = {fi.lambdas[j] - 1:.4g} is not >= {ERROR_FACTOR:g} x the "
                f"error bound {rep.errors[j]:.3g}")
    if rep.return_gaps[j] > RETURN_TOL or rep.return_errors[j] > RETURN_TOL:
        return (f"cycle {j + 1}: the state returns {rep.return_gaps[j]:.3g} from the start (error bound "
                f"{rep.return_errors[j]:.3g}; <= {RETURN_TOL:g} needed): the start is not on a cycle")
    return None


def _claim_problem(x0, lam, cycles):
    if abs(_norm(x0) - 1) > SECTION_TOL:
        return f"the start is not on the unit section: N = {_norm(x0):.12g}, 1 needed"
    if cycles < MIN_CYCLES:
        return f"{cycles} cycle(s) claimed, >= {MIN_CYCLES} needed"
    if lam <= 1:
        return f"claimed lambda {lam:g} is not above 1"
    return None


def replay_cycles(d: dict):
    """(CycleReplay or None, problem): the claimed cycle by the acceptance rule of the module docstring.

    None when the claim fails before any integration (start off the section, too few cycles, lambda
    <= 1) or the integration does (switches accumulating, overflow).  ValueError: malformed dict."""
    c, k, delta, p, x0, T, lam, cycles = _parse(d)
    prob = _claim_problem(x0, lam, cycles)
    if prob:
        return None, prob
    rep = CycleReplay(*(start_run(c, k, delta, p, x0, T, tol) for tol in (COARSE, FINE)))
    for _ in range(cycles):
        try:
            rep.coarse.advance()
            rep.fine.advance()
        except OverflowError as exc:
            return None, f"the replay stops: {exc} (sliding / Zeno or overflow): inconclusive"
        rep.measure(x0)
        rep.problem = _cycle_problem(rep)
        if rep.problem:
            return rep, rep.problem
    top = min(lam_j + e for lam_j, e in zip(rep.fine.lambdas, rep.errors))
    if lam > top:
        rep.problem = f"claimed lambda {lam:.8g} is above the replayed {top:.8g}"
    return rep, rep.problem


def replay_witness(d: dict):
    """(ok, text): the recorded cycle is accepted by the rule of the module docstring (ValueError: malformed)."""
    rep, prob = replay_cycles(d)
    head = f"replay ({METHOD} with located switches at rtol {COARSE[0]:g} and {FINE[0]:g})"
    if rep is None:
        return False, f"{head}: {prob}"
    fi = rep.fine
    text = (f"{head}, {len(fi.lambdas)} cycle(s): lambda per cycle {min(fi.lambdas):.6g} to {max(fi.lambdas):.6g} "
            f"(error bound {max(rep.errors):.2g}), return within {max(rep.return_gaps):.2g} of the start, "
            f"{len(fi.crossings[0])} switches per cycle")
    return rep.ok, f"{text}: {'diverges' if rep.ok else 'rejected: ' + str(prob)}"
