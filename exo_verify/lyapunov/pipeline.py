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
from typing import Callable, Optional

from ..defaults import PROOF_SPLIT
from .bracket import ProvenEnd, bracket_joint
from .candidates import families_for
from .certify import prove_certificate, search_certificate
from .delta_bisection import LargestDelta, largest_delta
from .deltas import check_range
from .proof import ProofBudget
from .report import GainsReport, JointReport


def necessary_condition(gains: dict, delta: float):
    """(ok, text): k3 > Delta is necessary for both controllers."""
    ok = gains["k3"] > delta
    return ok, f"k3 > Delta: {gains['k3']:g} {'>' if ok else '<='} {delta:g} (necessary, not sufficient)"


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


def _prove_given(rep, hints, budget, say, split: str = PROOF_SPLIT) -> None:
    """Prove given certificates (family, terms, exact coefficients) before any search; the first
    proven one is the joint's certificate (its proof is the whole evidence, no search is needed)."""
    for fam, terms, coeffs in hints:
        say(f"joint {rep.joint}: interval proof of the given {fam} coefficients")
        proof, _ = prove_certificate(rep.controller, rep.gains, rep.delta, terms, coeffs, budget, split)
        if proof is not None and proof.proven:
            rep.family, rep.terms, rep.coefficients, rep.proof = fam, list(terms), list(coeffs), proof
            rep.families_tried.append(fam)
            _mark_proven(rep, " (given, not searched)")
            return


def _mark_proven(rep, origin: str = "") -> None:
    rep.verdict = "proven"
    rep.rests_on = (f"interval proof over {rep.proof.n_boxes} boxes of the homogeneous section, "
                    f"margin {rep.proof.margin:.3g}, exact rational coefficients{origin}")


def _prove(rep, budget, say, split: str = PROOF_SPLIT) -> None:
    say(f"joint {rep.joint}: interval proof")
    rep.proof, rep.proof_note = prove_certificate(rep.controller, rep.gains, rep.delta, rep.terms,
                                                  rep.coefficients, budget, split)
    if rep.proof is not None and rep.proof.proven:
        _mark_proven(rep)
    else:
        rep.rests_on += f"; proof: {rep.proof_note or 'not proven'}"


def _refute(rep, refute_sim, say) -> None:
    if not rep.necessary_ok:
        rep.verdict = "refuted"
        rep.refutation = ("necessary condition violated: with d f/dt = Delta*sign(e3), "
                          "d|e3|/dt >= Delta - k3 >= 0, so e3 never converges")
        rep.rests_on = rep.refutation + " (exact)"
        return
    why = rep.search["reason"] if rep.search else "no family tried"
    rep.rests_on = (f"no coefficients found in families {', '.join(rep.families_tried)} ({why}); "
                    f"says nothing about stability")
    if rep.bracket is not None:
        _refute_by_bracket(rep)
        return
    if not refute_sim:
        return
    from .witness_search import search_witness

    say(f"joint {rep.joint}: divergence witness search")
    found = search_witness(rep.controller, rep.gains, rep.delta)
    if found.witness is not None:
        _take_witness(rep, found.witness)
    else:
        rep.rests_on += f"; divergence witness search: {found.basis}"


def _take_witness(rep, witness) -> None:
    rep.verdict = "refuted"
    rep.refutation = witness.summary()
    rep.rests_on = rep.refutation + " (simulation evidence, not a proof)"


def _refute_by_bracket(rep) -> None:
    b = rep.bracket
    if b.refuted is not None and rep.delta >= b.refuted and b.witness is not None:
        _take_witness(rep, b.witness)
        rep.rests_on += f"; admissible at Delta {rep.delta:g} >= {b.refuted:.6g}"
    else:
        rep.rests_on += f"; bracket: Delta {b.place(rep.delta)}"


def _bisect_families(rep, fams):
    """The families to bisect: the one that certified, else the richest of the order (each once)."""
    return [rep.family] if rep.family else [fams[-1]]


def _largest(rep, fams, say) -> None:
    best = LargestDelta(None, "")
    for fam_b in _bisect_families(rep, fams):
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


def _bracket(rep, fams, say) -> None:
    """The Delta bracket (:mod:`.bracket`): the families from the one that certified at the Delta
    asked up to the richest (all of them when none certified), the proof at the Delta asked standing
    for the proven end when the bracket's proves less."""
    ladder = fams[fams.index(rep.family):] if rep.family in fams else [fams[-1]]
    known = rep.delta if rep.certified else None
    prefix = f"joint {rep.joint}: "
    b = bracket_joint(rep.controller, rep.gains, ladder, known, rep.family, say=lambda m: say(prefix + m))
    if rep.proven and (b.proven.delta is None or b.proven.delta < rep.delta):
        b.proven = ProvenEnd(rep.delta, rep.family, f"interval proof at the Delta asked ({rep.family}); "
                                                    f"{b.proven.basis}", list(rep.terms),
                             list(rep.coefficients), rep.proof, b.proven.searches, b.proven.proofs)
    rep.bracket = b
    rep.largest_delta, rep.largest_delta_basis = b.proven.delta, f"bracket: {b.proven.basis}"
    if b.proven.family:
        rep.largest_delta_by_family[b.proven.family] = b.proven.delta


def verify_joint(controller: str, gains: dict, delta: float, joint: int = 1, family: str = "auto",
                 use_proof: bool = True, budget: ProofBudget = ProofBudget(), bisect: bool = True,
                 paper: bool = True, refute_sim: bool = True, bracket: bool = False,
                 progress: Optional[Callable[[str], None]] = None, given=(), split: str = PROOF_SPLIT) -> JointReport:
    """Verify one joint (gains k1, k2, k3 at Delta, rad/s^3); see :mod:`.report` for the verdicts.

    ``bisect``: the largest Delta of the search (numerical level); ``bracket`` (implies it): the
    proven and refuted ends of the Delta bracket (:mod:`.bracket`), which also decides the refutation.
    ``given``: certificates (family, terms, exact coefficients) proven first; the first one proven
    makes the joint "proven" without a search (synthesis hands over the scaled certificate of the
    normalised gains this way).  ``split``: the proofs' split rule (:func:`exo_verify.lyapunov.proof.prove`;
    the certified-region map and gain synthesis pass "smear").
    """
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
    if ok and use_proof and given:
        _prove_given(rep, given, budget, say, split)
    if ok and not rep.proven:
        _search_families(rep, fams, say)
    if rep.certified and use_proof:
        if rep.proof is None:           # a given certificate already carries its proof
            _prove(rep, budget, say, split)
    elif rep.certified:
        rep.proof_note = "interval proof not requested"
    if bracket:
        _bracket(rep, fams, say)
    elif bisect:
        _largest(rep, fams, say)
    if not rep.certified:
        _refute(rep, refute_sim, say)
    rep.seconds = time.perf_counter() - t0
    return rep


def _verify_job(controller, gains, delta, joint, family, use_proof, bisect, kw) -> JointReport:
    return verify_joint(controller, gains, delta, joint, family, use_proof, bisect=bisect, **kw)


def verify_gains(gainset, deltas, family: str = "auto", use_proof: bool = True, bisect: bool = True,
                 progress=None, delta_basis: str = "", workers: int = 1, **kw) -> GainsReport:
    """Verify every joint of a :class:`exo_verify.gains.GainSet` at ``deltas`` (n_joints,).

    Every joint's Delta and normalised gains are range-checked before any work is done.  With
    ``workers`` > 1 the joints run in parallel processes (:func:`exo_verify.parallel.run_jobs`; the
    same verdicts, and ``progress`` then hears of finished joints only).
    """
    for j in range(gainset.n_joints):
        check_range(gainset.controller, gainset.joint(j), float(deltas[j]), j + 1)
    args = [(gainset.controller, gainset.joint(j), float(deltas[j]), j + 1, family, use_proof, bisect)
            for j in range(gainset.n_joints)]
    if workers > 1 and gainset.n_joints > 1:
        from ..parallel import run_jobs

        say = progress or (lambda msg: None)
        reports = run_jobs(_verify_job, [a + (kw,) for a in args], workers=workers,
                           progress=lambda done, total: say(f"{done} of {total} joint(s) verified"))
    else:
        reports = [_verify_job(*a, dict(kw, progress=progress)) for a in args]
    return GainsReport(gainset.controller, reports, delta_basis)
