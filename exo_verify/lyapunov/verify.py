"""Per-joint verification: verdicts, largest certifiable Delta, reports.

Verdict levels (every report says which one and what it rests on):

* ``proven`` - the interval proof (:mod:`.interval_proof`, ``prove()``) bounded V > 0 and
  the worst-case V-dot < 0 over a whole homogeneous section (the unit cube scaled by Delta)
  for the exact rational coefficients reported.
* ``numerically verified`` - LP + exchange loop found coefficients, and an independent dense
  re-check (a grid and random points the search never saw, plus local maximisation) found
  no violation of the rounded coefficients.  NOT a proof.
* ``not certified`` - no family tried gave coefficients (LP infeasible on a finite working
  set, or the exchange did not converge, or the re-check failed).  Says nothing about
  stability: the family may be too small.
* ``refuted`` - a necessary condition fails (k3 <= Delta: d f/dt = Delta sign(e3) keeps |e3|
  from decreasing, exact), or the adversarial simulation (:mod:`.refute`) did not converge;
  the report names the policy and the initial state.

The search works at Delta = 1 by the exact scaling law (:mod:`.scaling`); the reported
coefficients are for the gains and Delta as given, in the coordinates of
:data:`terms.COORDINATES` (e-units), rounded to exact rationals *before* the proof.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction as Fr
from typing import Callable, List, Optional

import numpy as np

from . import direct, scaling
from .candidates import FAMILIES
from .terms import COORDINATES

LEVELS = ("proven", "numerically verified", "not certified", "refuted")
AUTO_ORDER = ("paper", "gf4", "gf5", "gf6")


@dataclass
class JointReport:
    """Verification result of one joint (1-based ``joint``)."""

    joint: int
    controller: str
    gains: dict
    delta: float
    verdict: str                       # one of LEVELS
    rests_on: str
    family: Optional[str] = None       # family that gave the coefficients
    families_tried: List[str] = field(default_factory=list)
    terms: list = field(default_factory=list)
    coefficients: List[Fr] = field(default_factory=list)
    necessary: str = ""
    necessary_ok: bool = True
    paper: Optional[object] = None     # paper_conditions.PaperConditions
    search: Optional[dict] = None
    dense: Optional[dict] = None
    proof: Optional[object] = None     # interval_proof.ProofResult
    proof_note: str = ""
    largest_delta: Optional[float] = None
    largest_delta_basis: str = ""
    largest_delta_by_family: dict = field(default_factory=dict)
    refutation: Optional[str] = None
    seconds: float = 0.0

    @property
    def certified(self) -> bool:
        return self.verdict in ("proven", "numerically verified")

    def to_json(self) -> dict:
        coords = COORDINATES[self.controller]
        out = {k: getattr(self, k) for k in ("joint", "controller", "gains", "delta", "verdict", "rests_on",
                                             "family", "families_tried", "necessary", "necessary_ok",
                                             "largest_delta", "largest_delta_basis", "largest_delta_by_family", "refutation", "seconds",
                                             "search", "dense", "proof_note")}
        out["terms"] = [t.to_json(coords) for t in self.terms]
        out["term_labels"] = [t.label(coords) for t in self.terms]
        out["coefficients"] = [str(c) for c in self.coefficients]
        out["paper_conditions"] = None if self.paper is None else {
            "status": self.paper.status, "summary": self.paper.summary(),
            "smallest_margin": _finite(self.paper.smallest_margin),
            "margins": {k: _finite(v) for k, v in self.paper.margins.items()},
            "not_evaluable": [{"condition": c, "undefined": s} for c, s in self.paper.not_evaluable]}
        out["proof"] = None if self.proof is None else {
            k: getattr(self.proof, k, None) for k in ("proven", "margin", "v_min", "vdot_max", "n_boxes",
                                                       "seconds", "reason")}
        return out


def _finite(x):
    return float(x) if np.isfinite(x) else None


def necessary_condition(gains: dict, delta: float):
    """(ok, text): k3 > Delta is necessary for both controllers."""
    ok = gains["k3"] > delta
    return ok, f"k3 > Delta: {gains['k3']:g} {'>' if ok else '<='} {delta:g} (necessary, not sufficient)"


#: normalised gains (Delta = 1) outside this range are beyond the LP's and the simulation's numerics
SUPPORTED_RANGE = (1e-6, 1e6)
#: Delta (rad/s^3) outside this range: the exact coefficients of V(e / Delta) leave double precision
DELTA_RANGE = (1e-4, 1e5)


def check_delta(delta: float, where: str = "delta") -> None:
    """InputError when Delta is outside :data:`DELTA_RANGE` (tested: proofs succeed within it)."""
    from ..errors import InputError

    lo, hi = DELTA_RANGE
    if not lo <= delta <= hi:
        raise InputError(f"{where} {delta:g}: outside the supported range [{lo:g}, {hi:g}] rad/s^3; "
                         f"rescale time or units (the verdict is scale-invariant by the homogeneity law)")


def check_range(controller: str, gains: dict, delta: float, joint: int = 1) -> None:
    """InputError when Delta or the gains normalised to Delta = 1 are outside the supported ranges."""
    from ..errors import InputError

    check_delta(delta, f"joint {joint}: Delta")
    kn = scaling.normalise(controller, gains, delta)
    lo, hi = SUPPORTED_RANGE
    bad = {k: v for k, v in kn.items() if not lo <= v <= hi}
    if bad:
        desc = ", ".join(f"{k} {v:.3g}" for k, v in bad.items())
        raise InputError(f"joint {joint}: gains normalised to Delta = 1 ({desc}) are outside the supported range "
                         f"[{lo:g}, {hi:g}]; check the units of the gains and of delta")


def families_for(option: str) -> List[str]:
    if option == "auto":
        return list(AUTO_ORDER)
    if option not in FAMILIES:
        raise ValueError(f"unknown family {option!r}")
    return [option]


def _search_at(controller, family, gains, delta, working=None):
    """Search at Delta by normalising to Delta = 1; returns (Family, SearchResult)."""
    kn = scaling.normalise(controller, gains, delta)
    fam = direct.prepare_family(controller, family, kn)
    res = direct.search(fam, [kn["k1"], kn["k2"], kn["k3"]], 1.0, working=working)
    return fam, res


def exact_coefficients(controller, family, terms, gains, delta, fam_norm, w_norm):
    """Map normalised coefficients to the given gains and Delta, as exact rationals.

    V_e(e) = V_z(e / Delta); the result lies exactly in the null space of the singular
    equality constraints of the *given* gains (3-STA), so those monomials vanish exactly.
    """
    w = np.array([wi * scaling.coefficient_factor(t, delta) for wi, t in zip(w_norm, terms)])
    w = w / np.max(np.abs(w))
    fam = direct.prepare_family(controller, family, gains, terms)
    y, *_ = np.linalg.lstsq(fam.basis, w, rcond=None)
    y_exact = [Fr(float(v)) for v in y]  # exact binary values: no coefficient is rounded away at any scale
    coeffs = [sum((b[i] * yv for b, yv in zip(fam.basis_exact, y_exact)), Fr(0)) for i in range(len(terms))]
    sign_ok = all(sum((r[i] * coeffs[i] for i in range(len(terms))), Fr(0)) <= 0 for r in fam.le_exact)
    fam.scale = fam_norm.scale * np.array([delta ** (1 / 3), delta ** 0.5, delta])
    return coeffs, fam, sign_ok


def _try_prove(controller, gains, delta, terms, coeffs, time_limit):
    try:
        from .interval_proof import prove  # helper C's module, imported lazily
    except Exception as exc:  # noqa: BLE001 - any import problem means "no proof available"
        return None, f"interval proof unavailable ({type(exc).__name__}: {exc})"
    try:
        res = prove(controller, dict(gains), float(delta), list(terms), list(coeffs), time_limit=time_limit)
    except Exception as exc:  # noqa: BLE001
        return None, f"interval proof failed to run ({type(exc).__name__}: {exc})"
    return res, str(getattr(res, "reason", ""))


def largest_delta(controller: str, family: str, gains: dict, known_ok: Optional[float] = None,
                  known_bad: Optional[float] = None, rel_tol: float = 0.05, max_evals: int = 8):
    """Largest Delta for which the LP + exchange search succeeds (bisection in log Delta).

    Feasibility is monotone in Delta (the worst-case V-dot grows with Delta).  The upper
    end starts at the necessary bound k3.  Returns (delta or None, basis text).
    """
    hi = min(known_bad or gains["k3"], gains["k3"])
    lo = known_ok
    working = None
    evals = 0
    if lo is None:
        cand = hi / 4
        while evals < 4 and cand > hi * 1e-4:
            _, r = _search_at(controller, family, gains, cand, working)
            evals += 1
            if r.feasible:
                lo, working = cand, r.working
                break
            hi, cand = cand, cand / 8
        if lo is None:
            return None, f"no Delta >= {cand:.3g} found certifiable with family {family} ({evals} searches)"
    while hi / lo > 1 + rel_tol and evals < max_evals:
        mid = float(np.sqrt(lo * hi))
        _, r = _search_at(controller, family, gains, mid, working)
        evals += 1
        if r.feasible:
            lo, working = mid, r.working
        else:
            hi = mid
    return lo, (f"bisection in Delta: LP+exchange succeeds at {lo:.4g}, fails (or necessary bound) at {hi:.4g} "
                f"(family {family}, {evals} searches; numerical level, not proven)")


def _certify_family(rep, controller, fname, gains, delta, say, attempts: int = 3,
                    search_delta: Optional[float] = None) -> bool:
    """Search, round, re-check; dense-check violators go back into the working set and the
    final re-check always uses a grid and random points (new seed) the search never saw.

    ``search_delta`` (>= delta) runs the search at a larger bound: worst-case V-dot grows with
    Delta, so coefficients that work at search_delta work at delta; the re-check (and the
    proof that follows) use the real delta.
    """
    working = None
    k = [gains["k1"], gains["k2"], gains["k3"]]
    sd = delta if search_delta is None else search_delta
    for attempt in range(attempts):
        fam_n, res = _search_at(controller, fname, gains, sd, working)
        rep.search = {"family": fname, "feasible": res.feasible, "lp_margin": _finite(res.t),
                      "rounds": res.rounds, "working_points": res.n_working, "reason": res.reason,
                      "attempt": attempt + 1}
        if not res.feasible:
            return False
        coeffs, fam_o, sign_ok = exact_coefficients(controller, fname, fam_n.terms, gains, sd, fam_n, res.w)
        wf = np.array([float(c) for c in coeffs])
        say(f"joint {rep.joint}: independent dense re-check ({fname}, attempt {attempt + 1})")
        dc = direct.dense_check(fam_o, k, delta, wf, n=57 + 4 * attempt, seed=1000 + attempt)
        rep.dense = {"passed": dc.passed and sign_ok, "points": dc.n_points, "min_V": dc.min_v,
                     "max_worst_Vdot": dc.max_vdot, "worst_point_x": dc.worst_point,
                     "singular_constraints_exact": sign_ok}
        if dc.passed and sign_ok:
            rep.family, rep.terms, rep.coefficients = fname, list(fam_n.terms), coeffs
            rep.verdict = "numerically verified"
            rep.rests_on = (f"LP+exchange ({res.rounds} rounds, {res.n_working} points) and a dense re-check on "
                            f"{dc.n_points} unseen points (max worst-case V-dot {dc.max_vdot:.3g}, min V "
                            f"{dc.min_v:.3g} on the unit cube); sampled evidence, NOT a proof")
            return True
        rep.search["reason"] += f"; dense re-check found a violation (max worst-case V-dot {dc.max_vdot:.3g})"
        working = np.vstack([res.working, dc.violators])
    return False


def verify_joint(controller: str, gains: dict, delta: float, joint: int = 1, family: str = "auto",
                 use_proof: bool = True, proof_time: float = 30.0, bisect: bool = True,
                 paper: bool = True, refute_sim: bool = True,
                 progress: Optional[Callable[[str], None]] = None) -> JointReport:
    """Verify one joint; see the module docstring for the verdict levels."""
    t0 = time.perf_counter()
    say = progress or (lambda msg: None)
    gains = {k: float(gains[k]) for k in ("k1", "k2", "k3")}
    check_range(controller, gains, delta, joint)
    ok, nec = necessary_condition(gains, delta)
    rep = JointReport(joint, controller, gains, float(delta), "not certified", "", necessary=nec, necessary_ok=ok)
    if paper:
        from .paper_conditions import evaluate
        say(f"joint {joint}: paper conditions")
        rep.paper = evaluate(controller, gains, delta)
    fams = families_for(family)
    if ok:
        for fname in fams:
            say(f"joint {joint}: LP + exchange, family {fname}")
            rep.families_tried.append(fname)
            if _certify_family(rep, controller, fname, gains, delta, say):
                break
        else:
            # far below the necessary bound the normalised gains are extreme and the LP is badly
            # scaled; by monotonicity in Delta a certificate searched at a larger Delta also holds here
            for sd in (gains["k3"] / 64, gains["k3"] / 16, gains["k3"] / 4):
                if sd <= 2 * delta or rep.certified:
                    continue
                for fname in fams:
                    say(f"joint {joint}: LP + exchange at Delta {sd:.3g} (monotone in Delta), family {fname}")
                    if _certify_family(rep, controller, fname, gains, delta, say, search_delta=sd):
                        rep.rests_on += f"; coefficients searched at Delta = {sd:.4g} >= {delta:g}"
                        break
    if rep.certified and use_proof:
        say(f"joint {joint}: interval proof")
        rep.proof, rep.proof_note = _try_prove(controller, gains, delta, rep.terms, rep.coefficients, proof_time)
        if rep.proof is not None and getattr(rep.proof, "proven", False):
            rep.verdict = "proven"
            rep.rests_on = (f"interval proof over {getattr(rep.proof, 'n_boxes', '?')} boxes of the homogeneous section, "
                            f"margin {getattr(rep.proof, 'margin', float('nan')):.3g}, exact rational coefficients")
        else:
            rep.rests_on += f"; proof: {rep.proof_note or 'not proven'}"
    elif rep.certified:
        rep.proof_note = "interval proof not requested"
    if not rep.certified:
        if not ok:
            rep.verdict = "refuted"
            rep.refutation = ("necessary condition violated: with d f/dt = Delta*sign(e3), "
                              "d|e3|/dt >= Delta - k3 >= 0, so e3 never converges")
            rep.rests_on = rep.refutation + " (exact)"
        else:
            why = rep.search["reason"] if rep.search else "no family tried"
            rep.rests_on = f"no coefficients found in families {', '.join(rep.families_tried)} ({why}); says nothing about stability"
            if refute_sim:
                from .refute import refute
                say(f"joint {joint}: adversarial simulation")
                # simulate at k3 = 1 (gains of moderate size whatever Delta is): e = k3 z, Delta -> Delta / k3
                kn = scaling.normalise(controller, gains, gains["k3"])
                rr = refute(controller, kn, delta / gains["k3"])
                if rr.refuted:
                    rep.verdict = "refuted"
                    rep.refutation = rr.summary(state_factor=gains["k3"])
                    rep.rests_on = rep.refutation + " (simulation evidence, not a proof)"
                else:
                    rep.rests_on += f"; adversarial simulation: {rr.summary()}"
    if bisect:
        # auto: the family that certified and the largest family (degrees are not nested)
        cand = [rep.family or fams[-1]] + ([fams[-1]] if family == "auto" and rep.family != fams[-1] else [])
        best = (None, "")
        for fam_b in cand:
            say(f"joint {joint}: largest certifiable Delta ({fam_b})")
            known_ok = delta if (rep.certified and fam_b == rep.family) else None
            known_bad = None if known_ok else (gains["k3"] if (rep.certified or not ok) else delta)
            d, basis = largest_delta(controller, fam_b, gains, known_ok, known_bad)
            rep.largest_delta_by_family[fam_b] = d
            if d is not None and (best[0] is None or d > best[0]):
                best = (d, basis)
            elif best[0] is None and not best[1]:
                best = (None, basis)
        rep.largest_delta, rep.largest_delta_basis = best
    rep.seconds = time.perf_counter() - t0
    return rep


def verify_gainset(gainset, deltas, family: str = "auto", use_proof: bool = True, bisect: bool = True,
                   progress=None, **kw) -> List[JointReport]:
    """Verify every joint of a :class:`exo_verify.gains.GainSet` at ``deltas`` (n_joints,)."""
    return [verify_joint(gainset.controller, gainset.joint(j), float(deltas[j]), j + 1, family, use_proof,
                         bisect=bisect, progress=progress, **kw) for j in range(gainset.n_joints)]


def basis_short(r: JointReport) -> str:
    """What a verdict rests on, in a few words (the full sentence is ``r.rests_on``)."""
    if r.verdict == "proven":
        return "interval proof"
    if r.verdict == "numerically verified":
        return "samples, NOT a proof"
    if r.verdict == "refuted":
        return "k3 <= Delta (exact)" if not r.necessary_ok else "adversarial simulation"
    return "no certificate found"


def format_table(reports: List[JointReport]) -> str:
    """Human-readable table, one row per joint, then what each verdict rests on."""
    head = (f"{'joint':>5}  {'k1':>7} {'k2':>7} {'k3':>7}  {'Delta':>7}  {'paper conditions':<34} {'verdict':<21} "
            f"{'family':<6} {'max Delta (family)':>18}  {'rests on':<22}")
    lines = [head, "-" * len(head)]
    for r in reports:
        pc = "-" if r.paper is None else {"fail": "fail", "pass": "pass", "not evaluable": "not evaluable"}[r.paper.status]
        if r.paper is not None and np.isfinite(r.paper.smallest_margin):
            pc += f" (min margin {r.paper.smallest_margin:.3g})"
        fams = [f for f, d in r.largest_delta_by_family.items() if d is not None and d == r.largest_delta]
        md = "-" if r.largest_delta is None else f"{r.largest_delta:.3g}" + (f" ({fams[0]})" if fams else "")
        g = r.gains
        lines.append(f"{r.joint:>5}  {g['k1']:>7.4g} {g['k2']:>7.4g} {g['k3']:>7.4g}  {r.delta:>7.4g}  {pc:<34} "
                     f"{r.verdict:<21} {r.family or '-':<6} {md:>18}  {basis_short(r):<22}")
    lines.append("")
    for r in reports:
        lines.append(f"joint {r.joint}: {r.verdict} - {r.rests_on}")
        lines.append(f"  necessary condition: {r.necessary}")
        if r.paper is not None:
            lines.append(f"  paper conditions: {r.paper.summary()}")
        if r.largest_delta_basis:
            lines.append(f"  largest certifiable Delta: {r.largest_delta_basis}")
    return "\n".join(lines)
