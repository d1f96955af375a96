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
from .witness_cycle import ATOL, MIN_EXCESS, RTOL, find_cycle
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
    rate_min: float = 0.005         # coarse growth rate of log N per tau worth confirming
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


def _cycle_at(controller, gains, delta, cands, budget):
    """The candidates near ``cands`` refined at ``delta`` (:func:`_rate_at`) and confirmed: (Witness or
    None, excess, refined candidates, reason).  ``excess`` = lambda - 1 - MIN_EXCESS of the best cycle
    found (positive exactly when a witness is confirmed), or None when no candidate settles on a cycle."""
    c = _rate_at(controller, gains, delta, cands, budget)
    best, why = None, "no cycle"
    for cand in c[:budget.confirmations]:
        w, conf = _confirm_candidate(controller, gains, delta, *cand, budget)
        if w is not None:
            return w, conf.lam - 1 - MIN_EXCESS, c, conf.reason
        if conf.period_tau > 0 and (best is None or conf.lam - 1 - MIN_EXCESS > best):
            best, why = conf.lam - 1 - MIN_EXCESS, conf.reason
    return None, best, c, why


def _narrow(controller, gains, state, rel_tol, budget, evals, max_evals):
    """Shrink the bracket [b, a] (a refuted by the confirmed witness ``w``, b not): Illinois regula
    falsi in log Delta on the excess lambda - 1 - MIN_EXCESS of the continued cycle while both ends
    have one (bisection otherwise, and after 6 steps).  Returns the new state and the evaluations."""
    a, ea, w, why, b, eb, cands = state
    last, first = 0, evals
    while a / b > 1 + rel_tol and evals < max_evals:
        la, lb = math.log(a), math.log(b)
        falsi = eb is not None and evals - first < 6 and ea > eb
        t = min(max(ea / (ea - eb), 0.05), 0.95) if falsi else 0.5
        mid = math.exp(la + t * (lb - la))
        wm, em, c, reason = _cycle_at(controller, gains, mid, cands, budget)
        evals += 1
        if wm is not None:
            a, ea, w, why, cands = mid, em, wm, reason, c
            eb, last = (eb / 2 if (last == 1 and eb is not None) else eb), 1
        else:
            b, eb = mid, em
            ea, last = (ea / 2 if last == -1 else ea), -1
    return (a, ea, w, why, b, eb, cands), evals


#: where a first witness is looked for, as shares of hi, when there is none at hi itself: near the
#: necessary bound (hi = k3) the coarse candidates are often numerical (the step check drops them)
#: while a policy diverges further down (measured on the UR5 gains: none at 0.95 and 1.0 k3, witnesses
#: at 0.75 and 0.85 k3)
SEED_SHARES = (0.9, 0.8, 0.65, 0.5)


def _seed(controller, gains, lo, hi, budget):
    """(Delta, the first witness found at hi or at SEED_SHARES of it, at or above lo, text): the
    upper end the bracket starts from; a witness at Delta refutes every larger Delta.  Without one,
    (hi, None, what was tried)."""
    tried, notes = [], []
    for share in (1.0,) + SEED_SHARES:
        d = float(hi) * share
        if d < lo:
            break
        w, notes = _find(controller, gains, d, budget)
        if w is not None:
            return d, w, notes
        tried.append(f"{d:.6g}" if not tried else f"{d:.4g}")
    return float(hi), None, (f"no witness at Delta = {', '.join(tried)} (a search at each, which excludes "
                             f"no witness below): {'; '.join(notes)}")


def smallest_refuted_delta(controller: str, gains: dict, lo: float, hi: float, rel_tol: float = 0.01,
                           budget: Budget = Budget(), max_evals: int = 14):
    """(smallest Delta in [lo, hi] with a confirmed witness (bracketed to ``rel_tol``) or None, its Witness, basis).

    Divergence under some admissible disturbance is monotone in Delta, so the set of refuted Delta
    is an interval [D*, inf).  The rule: a Delta is refuted where a divergence cycle is confirmed
    (:func:`.witness_cycle.find_cycle`: lambda - 1 >= MIN_EXCESS per period, error-controlled), and
    the bracket is narrowed on that cycle's own growth factor, the policy continued from the last
    confirmed witness and refined locally at each Delta (regula falsi on lambda - 1 - MIN_EXCESS in
    log Delta, bisection fallback); the coarse growth rate only filters the global search's
    candidates (it reads high near the limit: 0.016 per tau where lambda = 0.994).  The lower end is
    then searched globally (when a cycle is confirmed there the bracket moves down).  The result
    rests on the witness at its upper end only, a cycle certificate that ``check`` replays.
    """
    hi, w_hi, notes = _seed(controller, gains, lo, hi, budget)
    if w_hi is None:
        return None, None, notes
    p_hi = policy_params(controller, w_hi.policy)
    L = float(gains["k3"])
    # back to z-coordinates: the direction in z with the same sign of g, the state e / k3
    cands = [(0.0, physical_policy(controller, p_hi, 1.0 / L), np.array(w_hi.cycle["start"]) / L)]
    a, ea, w, why_hi = float(hi), w_hi.lam - 1 - MIN_EXCESS, w_hi, w_hi.summary()
    w_lo, eb, c_lo, why = _cycle_at(controller, gains, lo, cands, budget)
    if w_lo is not None:
        return float(lo), w_lo, f"witness already at the lower end Delta = {lo:g}: {why}"
    b, evals, checks = float(lo), 1, 0
    state, evals = _narrow(controller, gains, (a, ea, w, why_hi, b, eb, cands), rel_tol, budget, evals, max_evals)
    while state[4] > lo and checks < budget.global_checks:
        # the lower end was judged by a continued policy only: search it globally, go on below when refuted
        b = state[4]
        checks += 1
        g_b = [c for c in coarse_candidates(controller, gains, b, budget)[:budget.confirmations]
               if c[0] >= budget.rate_min]
        found = None
        for cand in g_b:
            wg, conf = _confirm_candidate(controller, gains, b, *cand, budget)
            if wg is not None:
                found = (wg, conf.lam - 1 - MIN_EXCESS, conf.reason, [cand])
                break
        evals += 1
        if found is None:
            break
        state, evals = _narrow(controller, gains, (b, found[1], found[0], found[2], float(lo), None, found[3]),
                               rel_tol, budget, evals, evals + max_evals)
    a, ea, w, why, b, eb, _ = state
    work = (f"{evals} cycle evaluations (each: {budget.bisect_batch} trajectories x {budget.refine_chunks * CHUNK} "
            f"steps, then at most {budget.confirmations} cycles)")
    below = ("no cycle found" if eb is None else f"the best cycle has lambda - 1 = {eb + MIN_EXCESS:.3g} "
             f"< {MIN_EXCESS:g}")
    return a, w, (f"bracket [{b:.6g}, {a:.6g}] (ratio {a / b:.4g}, {work}): at {b:.6g} {below}; "
                  f"confirmed witness at {a:.6g}: {why}")
