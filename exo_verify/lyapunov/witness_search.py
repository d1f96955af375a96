"""Search for a divergent admissible disturbance (a *witness*) and the smallest Delta that has one.

Policies and integrators: :mod:`.witness_policy`.  The search works at gains normalised to
k3 = 1 (:func:`.scaling.normalise` with Delta -> Delta / k3, e = k3 z), where the gains are of
moderate size whatever Delta is:

1. coarse: every direction a of a fixed deterministic set on the unit sphere (plus d = +-Delta)
   from two initial states of the unit section, compiled RK4 in tau; score = growth rate of log N
   per unit tau over the second half of the run;
2. refine: deterministic perturbations on the sphere around the best few, shrinking radius,
   each round continuing from the states the previous one ended in (on the attracting cycle);
3. step check: the best rates again with half the step (a numerical instability, whose rate
   grows like 1/h, does not reproduce and is dropped: the stiff DIC (1e6, 1e3, 2) case);
4. confirm: the best ones, in physical units, with :func:`.witness_cycle.find_cycle` (error
   control, event-located switches): the cycle the trajectory settles on, as a start on N = 1, a
   period in tau and the growth factor lambda > 1 per period.  Only a cycle becomes a
   :class:`Witness`, a divergence certificate that ``check`` replays
   (:mod:`.independent.witness_replay`).

Budgets count trajectories and steps, never seconds; every random choice has a fixed seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import scaling
from .witness_cycle import ATOL, RTOL, find_cycle
from .witness_policy import BATCH, CHUNK, CONFIRM_METHOD, NP, batch_rates, physical_policy

KIND_FEEDBACK, KIND_CONSTANT = "homogeneous switching feedback", "constant"
TAU_TEXT = "tau with dt = N(e) dtau"


@dataclass(frozen=True)
class Budget:
    """Work of one :func:`find_witness` (trajectories and steps; no wall-clock limit)."""

    n_directions: int = 62          # directions on the unit sphere in the coarse stage
    coarse_chunks: int = 40         # chunks of CHUNK = 100 RK4 steps per coarse trajectory
    refine_rounds: int = 3
    refine_chunks: int = 40
    n_refined: int = 4              # candidates kept for refinement
    confirmations: int = 2          # candidates confirmed with solve_ivp at most
    confirm_max_evals: int = 400_000
    global_checks: int = 2          # global searches at the lower end of the bracket
    bisect_batch: int = 32          # trajectories per rate evaluation while bracketing Delta
    rate_min: float = 0.05          # growth rate of log N per tau that counts as diverging
    seed: int = 20261215


@dataclass
class Witness:
    """A divergence certificate: policy and the cycle it drives (physical units at ``delta``), and how
    the cycle was computed (:mod:`.witness_cycle`)."""

    controller: str
    gains: dict
    delta: float
    policy: dict
    cycle: dict
    integrator: dict
    switches: int

    @property
    def lam(self) -> float:
        return float(self.cycle["lambda"])

    def summary(self) -> str:
        pol, cyc = self.policy, self.cycle
        ptxt = (f"d = {pol['sign'] * self.delta:+g}" if pol["kind"] == KIND_CONSTANT else
                f"d = {self.delta:g} sign({' + '.join(f'{a:.4g} h{i + 1}' for i, a in enumerate(pol['a']))})")
        return (f"witness: {self.controller} gains {self.gains} at Delta {self.delta:g}: {ptxt} from e = "
                f"{[float(f'{v:.6g}') for v in cyc['start']]} (N = 1) returns after tau {cyc['period_tau']:.6g} "
                f"dilated by lambda = {self.lam:.6g} > 1 ({self.switches} switches per cycle, {cyc['cycles']} "
                f"cycles, {self.integrator['method']} rtol {self.integrator['rtol']:g}): a divergent cycle")

    def to_dict(self) -> dict:
        return {"controller": self.controller, "gains": dict(self.gains), "delta": self.delta,
                "policy": dict(self.policy), "cycle": dict(self.cycle), "integrator": dict(self.integrator),
                "switches": self.switches}

    @classmethod
    def from_dict(cls, d: dict) -> "Witness":
        keys = ("controller", "gains", "delta", "policy", "cycle", "integrator", "switches")
        missing = [k for k in keys if k not in d]
        if missing:
            raise ValueError(f"witness dict lacks {', '.join(missing)}")
        return cls(d["controller"], {k: float(v) for k, v in d["gains"].items()}, float(d["delta"]),
                   dict(d["policy"]), dict(d["cycle"]), dict(d["integrator"]), int(d["switches"]))


def policy_params(controller: str, policy: dict) -> np.ndarray:
    """The 5 kernel parameters (a1..a4, c0) of a policy dict."""
    p = np.zeros(NP)
    if policy["kind"] == KIND_CONSTANT:
        p[4] = float(policy["sign"])
    else:
        a = [float(v) for v in policy["a"]]
        p[:len(a)] = a
    return p


def policy_dict(controller: str, p) -> dict:
    if not np.any(p[:4]):
        return {"kind": KIND_CONSTANT, "sign": int(np.sign(p[4]))}
    n = 4 if controller == "3sta" else 3
    return {"kind": KIND_FEEDBACK, "a": [float(v) for v in p[:n]],
            "coordinates": ["[e1]^(1/3)", "[e2]^(1/2)", "e3", "[psi]^(1/2)"][:n]}


def _dim(controller: str) -> int:
    return 4 if controller == "3sta" else 3


def directions(controller: str, n: int, seed: int) -> np.ndarray:
    """Deterministic directions (NP, m): the +-axes, then a Fibonacci sphere (DIC) or seeded points (3-STA)."""
    m = _dim(controller)
    axes = np.vstack([np.eye(m), -np.eye(m)])
    rest = max(n - len(axes), 0)
    if m == 3:
        i = np.arange(rest) + 0.5
        z = 1 - 2 * i / rest
        r, phi = np.sqrt(1 - z ** 2), math.pi * (3 - math.sqrt(5)) * i
        pts = np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)
    else:
        pts = np.random.default_rng(seed).normal(size=(rest, m))
        pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    A = np.vstack([axes, pts])
    P = np.zeros((NP, len(A)))
    P[:m] = A.T
    return P


def _setting(controller, gains):
    L = float(gains["k3"])
    kn = scaling.normalise(controller, gains, L)
    k = [kn["k1"], kn["k2"], kn["k3"]]
    stiff = max(1.0, math.sqrt(k[0]), k[1], k[2])
    return L, k, min(0.01, 0.05 / stiff)


def _perturb(controller, p, radius, count, rng) -> np.ndarray:
    m = _dim(controller)
    if not np.any(p[:4]):                        # constant policy: nothing to perturb
        return np.tile(p[:, None], (1, count))
    A = p[:m][None, :] + radius * rng.normal(size=(count, m))
    A[0] = p[:m]
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    P = np.zeros((NP, count))
    P[:m] = A.T
    return P


def local_search(controller, k, dn, h, cands, budget: Budget, rounds: int, rng, batch: int = BATCH):
    """Refine candidates [(rate, p, x)] by perturbation rounds; returns them sorted by rate (best first)."""
    per = max(batch // max(len(cands), 1), 1)
    for r in range(rounds):
        radius = 0.3 * 0.3 ** r
        P = np.hstack([_perturb(controller, p, radius, per, rng) for _, p, _ in cands])
        X = np.hstack([np.tile(x[:, None], (1, per)) for _, _, x in cands])
        rates, finals = batch_rates(controller, k, P, X, dn, h, budget.refine_chunks, batch)
        new = []
        for j in range(len(cands)):
            sl = slice(j * per, (j + 1) * per)
            i = j * per + int(np.argmax(rates[sl]))
            new.append((float(rates[i]), P[:, i].copy(), finals[:, i].copy()))
        cands = new
    return sorted(cands, key=lambda c: -c[0])


def coarse_candidates(controller: str, gains: dict, delta: float, budget: Budget):
    """Coarse + refined candidates [(rate, p in z, final z)] at normalised gains (best first)."""
    L, k, h = _setting(controller, gains)
    dn = float(delta) / L
    D = directions(controller, budget.n_directions, budget.seed)
    consts = np.zeros((NP, 2))
    consts[4] = [1.0, -1.0]
    D = np.hstack([D, consts])
    X0 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).T
    P = np.repeat(D, X0.shape[1], axis=1)
    X = np.tile(X0, (1, D.shape[1]))
    rates, finals = batch_rates(controller, k, P, X, dn, h, budget.coarse_chunks)
    order = np.argsort(-rates)[:budget.n_refined]
    cands = [(float(rates[i]), P[:, i].copy(), finals[:, i].copy()) for i in order]
    rng = np.random.default_rng(budget.seed)
    return local_search(controller, k, dn, h, cands, budget, budget.refine_rounds, rng)


def _confirm_candidate(controller, gains, delta, rate, p, z, budget):
    """(Witness or None, the :class:`.witness_cycle.Cycle` found from the candidate's final state)."""
    L = float(gains["k3"])
    pp = physical_policy(controller, p, L)
    e0 = [L * float(v) for v in z]
    c = find_cycle(controller, gains, delta, pp, e0, max_evals=budget.confirm_max_evals)
    if not c.found:
        return None, c
    integ = {"method": CONFIRM_METHOD, "rtol": RTOL, "atol": ATOL, "time": TAU_TEXT}
    w = Witness(controller, {n: float(gains[n]) for n in ("k1", "k2", "k3")}, float(delta), policy_dict(controller, pp),
                c.record(), integ, int(c.switches))
    return w, c


def find_witness(controller: str, gains: dict, delta: float, budget: Budget = Budget()) -> Optional[Witness]:
    """A confirmed divergent (policy, initial state) at ``delta``, or None (see the module docstring)."""
    return search_witness(controller, gains, delta, budget).witness


@dataclass(frozen=True)
class WitnessSearch:
    """:func:`search_witness`: the witness (None: none confirmed) and what the search did."""

    witness: Optional[Witness]
    basis: str


def search_witness(controller: str, gains: dict, delta: float, budget: Budget = Budget()) -> WitnessSearch:
    """:func:`find_witness` with the text of what was tried (for reports)."""
    w, notes = _find(controller, gains, delta, budget)
    return WitnessSearch(w, w.summary() if w is not None else "no divergence witness: " + "; ".join(notes))


def step_check(controller, gains, delta, cands, budget):
    """Rates of the candidates again with half the step over the same tau: a numerical instability
    (its rate grows like 1/h) does not reproduce, a divergence of the flow does."""
    L, k, h = _setting(controller, gains)
    P = np.stack([c[1] for c in cands], 1)
    X = np.stack([c[2] for c in cands], 1)
    r2, _ = batch_rates(controller, k, P, X, float(delta) / L, h / 2, 2 * budget.refine_chunks)
    return [abs(r2[i] - c[0]) <= 0.2 * abs(c[0]) + 0.02 for i, c in enumerate(cands)], r2


def _find(controller, gains, delta, budget):
    cands = [c for c in coarse_candidates(controller, gains, delta, budget)[:budget.confirmations]
             if c[0] >= budget.rate_min]
    notes = []
    if cands:
        same, r2 = step_check(controller, gains, delta, cands, budget)
        notes = [f"rate {c[0]:.3g} is {r2[i]:.3g} with half the step: numerical, not confirmed"
                 for i, c in enumerate(cands) if not same[i]]
        cands = [c for i, c in enumerate(cands) if same[i]]
    for rate, p, z in cands:
        w, c = _confirm_candidate(controller, gains, delta, rate, p, z, budget)
        notes.append(f"rate {rate:.3g}: {c.reason}")
        if w is not None:
            return w, notes
    return None, notes + [f"no candidate confirmed (diverging needs a coarse rate >= {budget.rate_min:g} per tau)"]


def _rate_at(controller, gains, delta, cands, budget):
    """Refined candidates near ``cands`` at ``delta`` (one round of BATCH trajectories, fixed seed)."""
    L, k, h = _setting(controller, gains)
    rng = np.random.default_rng(budget.seed + 1)
    return local_search(controller, k, float(delta) / L, h, cands, budget, 1, rng, budget.bisect_batch)


def _narrow(controller, gains, state, rel_tol, budget, evals, max_evals):
    """Shrink the bracket: r(a) >= rate_min (refuted side, a > b), r(b) < rate_min; Illinois regula
    falsi in log Delta for the first steps, then bisection."""
    a, ra, b, rb, cands = state
    last, first = 0, evals
    while a / b > 1 + rel_tol and evals < max_evals:
        la, lb = math.log(a), math.log(b)
        t = min(max(ra / (ra - rb), 0.05), 0.95) if evals - first < 4 else 0.5
        mid = math.exp(la + t * (lb - la))
        c = _rate_at(controller, gains, mid, cands, budget)
        evals += 1
        if c[0][0] >= budget.rate_min:
            a, ra, cands = mid, c[0][0] - budget.rate_min, c
            rb, last = (rb / 2 if last == 1 else rb), 1
        else:
            b, rb = mid, c[0][0] - budget.rate_min
            ra, last = (ra / 2 if last == -1 else ra), -1
    return a, ra, b, rb, cands, evals


def smallest_refuted_delta(controller: str, gains: dict, lo: float, hi: float, rel_tol: float = 0.01,
                           budget: Budget = Budget(), max_evals: int = 14):
    """(smallest Delta in [lo, hi] with a confirmed witness (bracketed to ``rel_tol``) or None, its Witness, basis).

    Divergence under some admissible disturbance is monotone in Delta, so the set of refuted Delta
    is an interval [D*, inf): the bracket is narrowed on the growth rate r(Delta) of the best policy
    (refined locally at each Delta; regula falsi on r - rate_min in log Delta, bisection fallback);
    the lower end is then searched globally (when a policy diverges there the bracket moves down),
    and the upper end is confirmed by a divergence cycle (moved up by rel_tol when none is found).
    """
    w_hi, notes = _find(controller, gains, hi, budget)
    if w_hi is None:
        return None, None, f"no witness at Delta = {hi:g} (hence none in [{lo:g}, {hi:g}]): {'; '.join(notes)}"
    p_hi = policy_params(controller, w_hi.policy)
    L = float(gains["k3"])
    # back to z-coordinates: the direction in z with the same sign of g, the state e / k3
    cands = [(0.0, physical_policy(controller, p_hi, 1.0 / L), np.array(w_hi.cycle["start"]) / L)]
    cands = _rate_at(controller, gains, hi, cands, budget)
    a, ra = float(hi), cands[0][0] - budget.rate_min
    c_lo = _rate_at(controller, gains, lo, cands, budget)
    b, rb = float(lo), c_lo[0][0] - budget.rate_min
    evals = 2
    if rb >= 0:
        for c in c_lo[:budget.confirmations]:
            w, conf = _confirm_candidate(controller, gains, lo, *c, budget)
            if w is not None:
                return float(lo), w, f"witness already at the lower end Delta = {lo:g}: {conf.reason}"
        rb = -1e-9
    a, ra, b, rb, cands, evals = _narrow(controller, gains, (a, ra, b, rb, cands), rel_tol, budget, evals, max_evals)
    checks = 0
    while b > lo and checks < budget.global_checks:
        # the lower end was judged by a local search only: search it globally, go on below when refuted
        g_b = coarse_candidates(controller, gains, b, budget)
        checks += 1
        if g_b[0][0] < budget.rate_min:
            break
        a, ra, cands = b, g_b[0][0] - budget.rate_min, g_b[:1]
        c_lo = _rate_at(controller, gains, lo, cands, budget)
        evals += 1
        if c_lo[0][0] >= budget.rate_min:
            a, cands = float(lo), c_lo
            break
        b, rb = float(lo), c_lo[0][0] - budget.rate_min
        a, ra, b, rb, cands, evals = _narrow(controller, gains, (a, ra, b, rb, cands), rel_tol, budget, evals,
                                             evals + max_evals)
    work = f"{evals} rate evaluations of {budget.bisect_batch} trajectories x {budget.refine_chunks * CHUNK} steps"
    for _ in range(4):
        for c in cands[:budget.confirmations]:
            w, conf = _confirm_candidate(controller, gains, a, *c, budget)
            if w is not None:
                return a, w, (f"bracket [{b:.6g}, {a:.6g}] (ratio {a / b:.4g}, {work}): no policy of the global "
                              f"search has growth rate >= {budget.rate_min:g} per tau at {b:.6g}; "
                              f"confirmed witness at {a:.6g}: {conf.reason}")
        if a >= hi:
            break
        b, a = a, min(a * (1 + rel_tol), hi)
        cands = _rate_at(controller, gains, a, cands, budget)
    return float(hi), w_hi, f"no confirmation below hi ({work}); the witness at hi = {hi:g} stands"
