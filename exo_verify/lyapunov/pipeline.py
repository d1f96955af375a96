"""Verification of gains, joint by joint: the stages a gains file walks to its verdicts.

    error system -> necessary condition -> paper conditions -> certificate search (family by
    family) -> interval proof -> refutation (when nothing certified) -> largest Delta

:func:`verify_joint` runs them for one joint and returns a :class:`~.report.JointReport`;
:func:`verify_gains` runs every joint of a gains file and returns a
:class:`~.report.GainsReport`.  Verdict levels and what each rests on: :mod:`.report`.

The search works at Delta = 1 by the exact scaling law (:mod:`.scaling`); the reported
coefficients are for the gains and Delta as given, in the coordinates of
:data:`terms.COORDINATES` (e-units), fixed as exact rationals *before* the proof.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, List, Optional

import numpy as np

from ..defaults import FAMILY_ORDER, LARGEST_DELTA_MAX_SEARCHES, LARGEST_DELTA_REL_TOL
from . import scaling
from .candidates import FAMILIES
from .certify import prove_certificate, search_certificate, search_coefficients
from .deltas import check_range
from .proof import ProofBudget
from .report import GainsReport, JointReport


def necessary_condition(gains: dict, delta: float):
    """(ok, text): k3 > Delta is necessary for both controllers."""
    ok = gains["k3"] > delta
    return ok, f"k3 > Delta: {gains['k3']:g} {'>' if ok else '<='} {delta:g} (necessary, not sufficient)"


def families_for(option: str) -> List[str]:
    """The families ``--family`` names: one, or all of :data:`~exo_verify.defaults.FAMILY_ORDER` for auto."""
    if option == "auto":
        return list(FAMILY_ORDER)
    if option not in FAMILIES:
        raise ValueError(f"unknown family {option!r}")
    return [option]


@dataclass(frozen=True)
class LargestDelta:
    """Largest Delta at which the search succeeds (None: none found) and how it was found."""

    value: Optional[float]
    basis: str


def largest_delta(controller: str, family: str, gains: dict, known_ok: Optional[float] = None,
                  known_bad: Optional[float] = None, rel_tol: float = LARGEST_DELTA_REL_TOL,
                  max_evals: int = LARGEST_DELTA_MAX_SEARCHES) -> LargestDelta:
    """Largest Delta for which the LP + exchange search succeeds (bisection in log Delta).

    Feasibility is monotone in Delta (the worst-case V-dot grows with Delta).  The upper
    end starts at the necessary bound k3.  Numerical level, not proven.
    """
    hi = min(known_bad or gains["k3"], gains["k3"])
    lo, working, evals = known_ok, None, 0
    if lo is None:
        cand = hi / 4
        while evals < 4 and cand > hi * 1e-4:
            _, r = search_coefficients(controller, family, gains, cand, working)
            evals += 1
            if r.feasible:
                lo, working = cand, r.working
                break
            hi, cand = cand, cand / 8
        if lo is None:
            return LargestDelta(None, f"no Delta >= {cand:.3g} found certifiable with family {family} "
                                      f"({evals} searches)")
    while hi / lo > 1 + rel_tol and evals < max_evals:
        mid = float(np.sqrt(lo * hi))
        _, r = search_coefficients(controller, family, gains, mid, working)
        evals += 1
        if r.feasible:
            lo, working = mid, r.working
        else:
            hi = mid
    return LargestDelta(lo, f"bisection in Delta: LP+exchange succeeds at {lo:.4g}, fails (or necessary bound) at "
                            f"{hi:.4g} (family {family}, {evals} searches; numerical level, not proven)")


def _take(rep: JointReport, cs) -> bool:
    """Record a certificate search in the report; True when it found coefficients."""
    rep.search = cs.search if cs.search is not None else rep.search
    rep.dense = cs.dense if cs.dense is not None else rep.dense
    if cs.found:
        rep.family, rep.terms, rep.coefficients = cs.family, cs.terms, cs.coefficients
        rep.verdict, rep.rests_on = "numerically verified", cs.rests_on
    return cs.found


def _search_families(rep, fams, say) -> None:
    gains, delta, c = rep.gains, rep.delta, rep.controller
    for fname in fams:
        say(f"joint {rep.joint}: LP + exchange, family {fname}")
        rep.families_tried.append(fname)
        if _take(rep, search_certificate(c, fname, gains, delta, rep.joint, say)):
            return
    # far below the necessary bound the normalised gains are extreme and the LP is badly
    # scaled; by monotonicity in Delta a certificate searched at a larger Delta also holds here
    for sd in (gains["k3"] / 64, gains["k3"] / 16, gains["k3"] / 4):
        if sd <= 2 * delta or rep.certified:
            continue
        for fname in fams:
            say(f"joint {rep.joint}: LP + exchange at Delta {sd:.3g} (monotone in Delta), family {fname}")
            if _take(rep, search_certificate(c, fname, gains, delta, rep.joint, say, search_delta=sd)):
                rep.rests_on += f"; coefficients searched at Delta = {sd:.4g} >= {delta:g}"
                break


def _prove(rep, budget, say) -> None:
    say(f"joint {rep.joint}: interval proof")
    rep.proof, rep.proof_note = prove_certificate(rep.controller, rep.gains, rep.delta, rep.terms,
                                                  rep.coefficients, budget)
    if rep.proof is not None and rep.proof.proven:
        rep.verdict = "proven"
        rep.rests_on = (f"interval proof over {rep.proof.n_boxes} boxes of the homogeneous section, "
                        f"margin {rep.proof.margin:.3g}, exact rational coefficients")
    else:
        rep.rests_on += f"; proof: {rep.proof_note or 'not proven'}"


def _refute(rep, refute_sim, say) -> None:
    gains, delta = rep.gains, rep.delta
    if not rep.necessary_ok:
        rep.verdict = "refuted"
        rep.refutation = ("necessary condition violated: with d f/dt = Delta*sign(e3), "
                          "d|e3|/dt >= Delta - k3 >= 0, so e3 never converges")
        rep.rests_on = rep.refutation + " (exact)"
        return
    why = rep.search["reason"] if rep.search else "no family tried"
    rep.rests_on = (f"no coefficients found in families {', '.join(rep.families_tried)} ({why}); "
                    f"says nothing about stability")
    if not refute_sim:
        return
    from .adversarial import refute

    say(f"joint {rep.joint}: adversarial simulation")
    # simulate at k3 = 1 (gains of moderate size whatever Delta is): e = k3 z, Delta -> Delta / k3
    kn = scaling.normalise(rep.controller, gains, gains["k3"])
    rr = refute(rep.controller, kn, delta / gains["k3"])
    if rr.refuted:
        rep.verdict = "refuted"
        rep.refutation = rr.summary(state_factor=gains["k3"])
        rep.rests_on = rep.refutation + " (simulation evidence, not a proof)"
    else:
        rep.rests_on += f"; adversarial simulation: {rr.summary()}"


def _largest(rep, family, fams, say) -> None:
    # auto: the family that certified and the largest family (degrees are not nested)
    cand = [rep.family or fams[-1]] + ([fams[-1]] if family == "auto" and rep.family != fams[-1] else [])
    best = LargestDelta(None, "")
    for fam_b in cand:
        say(f"joint {rep.joint}: largest certifiable Delta ({fam_b})")
        known_ok = rep.delta if (rep.certified and fam_b == rep.family) else None
        known_bad = None if known_ok else (rep.gains["k3"] if (rep.certified or not rep.necessary_ok) else rep.delta)
        found = largest_delta(rep.controller, fam_b, rep.gains, known_ok, known_bad)
        rep.largest_delta_by_family[fam_b] = found.value
        if found.value is not None and (best.value is None or found.value > best.value):
            best = found
        elif best.value is None and not best.basis:
            best = LargestDelta(None, found.basis)
    rep.largest_delta, rep.largest_delta_basis = best.value, best.basis


def verify_joint(controller: str, gains: dict, delta: float, joint: int = 1, family: str = "auto",
                 use_proof: bool = True, budget: ProofBudget = ProofBudget(), bisect: bool = True,
                 paper: bool = True, refute_sim: bool = True,
                 progress: Optional[Callable[[str], None]] = None) -> JointReport:
    """Verify one joint (gains k1, k2, k3 at Delta, rad/s^3); see :mod:`.report` for the verdicts."""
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
        _search_families(rep, fams, say)
    if rep.certified and use_proof:
        _prove(rep, budget, say)
    elif rep.certified:
        rep.proof_note = "interval proof not requested"
    if not rep.certified:
        _refute(rep, refute_sim, say)
    if bisect:
        _largest(rep, family, fams, say)
    rep.seconds = time.perf_counter() - t0
    return rep


def verify_gains(gainset, deltas, family: str = "auto", use_proof: bool = True, bisect: bool = True,
                 progress=None, delta_basis: str = "", **kw) -> GainsReport:
    """Verify every joint of a :class:`exo_verify.gains.GainSet` at ``deltas`` (n_joints,).

    Every joint's Delta and normalised gains are range-checked before any work is done.
    """
    for j in range(gainset.n_joints):
        check_range(gainset.controller, gainset.joint(j), float(deltas[j]), j + 1)
    reports = [verify_joint(gainset.controller, gainset.joint(j), float(deltas[j]), j + 1, family, use_proof,
                            bisect=bisect, progress=progress, **kw) for j in range(gainset.n_joints)]
    return GainsReport(gainset.controller, reports, delta_basis)
