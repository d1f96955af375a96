"""The verdict gap of one joint: the largest proven Delta and the smallest refuted Delta.

Both ends are monotone in Delta, and each is a statement about a whole half-line:

* **proven** ``Delta_p``: an interval proof (:mod:`.proof`) of exact coefficients at ``Delta_p``.
  The worst-case V-dot, nominal V-dot + Delta |dV/de3|, grows with Delta, so the same certificate
  proves every Delta <= Delta_p.
* **refuted** ``Delta_r``: either the necessary condition (at Delta = k3 the disturbance
  d = Delta sign(e3) gives d|e3|/dt >= 0, so e3 never converges: exact), or a divergence witness
  (:mod:`.witness_search`: a homogeneous switching disturbance and a cycle of the projected flow
  along which N grows by lambda > 1 per period, which ``check`` replays at two tolerances with a
  stated error bound).  A disturbance admissible at Delta_r is admissible at every larger Delta.

:func:`bracket_joint` computes the two ends independently.  :func:`largest_proven_delta` finds
Delta_p below k3 (refuted exactly): the families, cheapest first from the one that certified at the
Delta asked, are searched (LP + exchange) at k3 / (1 + rel_tol), and the first that succeeds is used
(no family can prove more than the exact refutation allows); when none does, the richest is bisected in
log Delta to ``rel_tol`` (its failing end has no coefficients in the family, so no proof there
either).  The proof is then run at the search's succeeding end; when that proof fails, the proof
itself is bisected downwards.  One family is bisected, once.

All budgets are work (searches, boxes, trajectories), so the bracket is the same on any machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Callable, Optional

import numpy as np

from ..defaults import (
    BRACKET_CERTIFICATE_SEARCH,
    BRACKET_MAX_PROOFS,
    BRACKET_MAX_SEARCHES,
    BRACKET_PROOF_MAX_BOXES,
    BRACKET_REL_TOL,
    BRACKET_SEARCH,
    BRACKET_WITNESS_RANGE,
)
from .candidates import families_for
from .certify import prove_certificate, search_certificate, search_coefficients
from .delta_bisection import largest_delta
from .proof import ProofBudget


@dataclass
class ProvenEnd:
    """The proven end: ``delta`` (None: no proof at any Delta tried) and the certificate proving it."""

    delta: Optional[float]
    family: Optional[str]
    basis: str
    terms: list = field(default_factory=list)
    coefficients: list = field(default_factory=list)
    proof: Optional[object] = None           # proof.ProofResult
    searches: int = 0
    proofs: int = 0

    def entry(self, joint: int, controller: str, gains: dict) -> Optional[dict]:
        """A certificate entry (:mod:`.certificate`) of the proof at ``delta``; None without one."""
        if self.delta is None:
            return None
        return {"joint": joint, "controller": controller, "gains": dict(gains), "delta": self.delta,
                "family": self.family, "terms": self.terms, "coefficients": self.coefficients,
                "proof": self.proof, "evidence": {"role": "proven end of the Delta bracket", "basis": self.basis}}


@dataclass
class Bracket:
    """Delta_proven <= Delta_refuted of one joint, and what each end rests on (rad/s^3)."""

    proven: ProvenEnd
    refuted: Optional[float]
    refuted_by: Optional[str]                # "necessary condition" | "witness" | None
    refuted_basis: str
    witness: Optional[object] = None         # witness_search.Witness

    @property
    def ratio(self) -> Optional[float]:
        if self.proven.delta is None or self.refuted is None:
            return None
        return self.refuted / self.proven.delta

    def place(self, delta: float) -> str:
        """Where ``delta`` lies: proven range, the gap, or refuted range (one phrase)."""
        p, r = self.proven.delta, self.refuted
        if p is not None and delta <= p:
            return f"inside the proven range (Delta {delta:g} <= {p:.4g})"
        if r is not None and delta >= r:
            return f"inside the refuted range (Delta {delta:g} >= {r:.4g}, {self.refuted_by})"
        lo = f"{p:.4g}" if p is not None else "no proof"
        hi = f"{r:.4g}" if r is not None else "no refutation"
        return f"in the gap ({lo} < Delta {delta:g} < {hi}): neither proven nor refuted"

    def to_json(self) -> dict:
        return {"proven": self.proven.delta, "refuted": self.refuted, "ratio": self.ratio,
                "family": self.proven.family, "refuted_by": self.refuted_by,
                "proven_basis": self.proven.basis, "refuted_basis": self.refuted_basis,
                "witness": None if self.witness is None else self.witness.to_dict(),
                "searches": self.proven.searches, "proofs": self.proven.proofs}

    def summary(self) -> str:
        p = "none" if self.proven.delta is None else f"{self.proven.delta:.4g}"
        r = "none" if self.refuted is None else f"{self.refuted:.4g}"
        ratio = "-" if self.ratio is None else f"{self.ratio:.3g}"
        return (f"proven Delta {p} ({self.proven.family or '-'}), refuted Delta {r} ({self.refuted_by or '-'}), "
                f"ratio {ratio}")


def _proof_at(controller, family, gains, delta, budget, search, working=None):
    """(CertificateSearch, ProofResult or None) at ``delta``; the proof only when coefficients exist.
    ``search``: the search options; ``working``: the first search's initial working set."""
    cs = search_certificate(controller, family, gains, delta, working=working, search_options=search)
    if not cs.found:
        return cs, None
    proof, _ = prove_certificate(controller, gains, delta, cs.terms, cs.coefficients, budget)
    return cs, proof


def _working(cs, working):
    """The working set the next certificate search starts from: that of ``cs`` when it found one."""
    return cs.working if cs.found and cs.working is not None else working


def _proven(cs, proof, delta, family, basis, searches, proofs) -> ProvenEnd:
    return ProvenEnd(float(delta), family, basis, list(cs.terms), [Fraction(c) for c in cs.coefficients], proof,
                     searches, proofs)


def _ladder(controller, families, gains, top, say, search):
    """(the first family, cheapest first, whose search succeeds at ``top``, the searches spent, its
    working set)."""
    for n, fam in enumerate(families, 1):
        say(f"bracket: search at Delta {top:.5g} ({fam})")
        _, r = search_coefficients(controller, fam, gains, top, **search)
        if r.feasible:
            return fam, n, r.working
    return None, len(families), None


def _search_end(controller, families, gains, ceiling, known_ok, known_family, rel_tol, max_searches, say, search):
    """(family, Delta where the search succeeds, text on why no larger Delta, searches, the working set
    of the search that succeeded there or None, whether that Delta is the end of a bisection)."""
    top = ceiling / (1 + rel_tol)
    if known_ok is not None and known_ok >= top:
        return known_family, known_ok, f"the refuted end {ceiling:.6g} is within {rel_tol:.0%}", 0, None, False
    fam, n, working = _ladder(controller, families, gains, top, say, search)
    if fam is not None:
        return fam, top, f"the refuted end {ceiling:.6g} is within {rel_tol:.0%}", n, working, False
    fam = families[-1]
    say(f"bracket: largest Delta of the search ({fam})")
    lp = largest_delta(controller, fam, gains, known_ok=known_ok if known_family == fam else None, known_bad=top,
                       rel_tol=rel_tol, max_evals=max_searches, search_options=search)
    if lp.value is None:
        return fam, None, lp.basis, n + lp.searches, None, True
    return (fam, lp.value, f"the search finds no coefficients at {lp.fails_at:.6g}", n + lp.searches, lp.working,
            True)


def largest_proven_delta(controller: str, families, gains: dict, ceiling: float, known_ok: Optional[float] = None,
                         known_family: Optional[str] = None, rel_tol: float = BRACKET_REL_TOL,
                         max_searches: int = BRACKET_MAX_SEARCHES, max_proofs: int = BRACKET_MAX_PROOFS,
                         budget: ProofBudget = ProofBudget(max_boxes=BRACKET_PROOF_MAX_BOXES),
                         say: Optional[Callable[[str], None]] = None,
                         floor: Optional[float] = None, search: Optional[dict] = None,
                         certificate_search: Optional[dict] = None) -> ProvenEnd:
    """The largest Delta (rad/s^3) below ``ceiling`` (the refuted end) with an interval proof.

    ``families``, cheapest first: the first whose search succeeds within ``rel_tol`` of the ceiling is
    used (none larger can do better than the refuted end allows); when none does, the last (richest)
    is bisected.  ``known_ok``: a Delta at which ``known_family``'s search is known to succeed.
    ``floor``: a Delta the caller has proven with a certificate of its own; the proofs step down no
    further than it (a proof at or below it would prove less than the caller's), and when none holds
    above it the result has no Delta (the caller's proof stands for the proven end).
    ``search``: the options of the searches that locate the end, the ladder and the bisection
    (:func:`.certify.search_coefficients`; default :data:`~exo_verify.defaults.BRACKET_SEARCH`);
    ``certificate_search``: those of the searches whose coefficients are proven (default
    :data:`~exo_verify.defaults.BRACKET_CERTIFICATE_SEARCH`).  Each certificate search starts from the
    working set of the last search that succeeded; only the interval proof makes an end proven.
    """
    say = say or (lambda msg: None)
    search = dict(BRACKET_SEARCH if search is None else search)
    cert = dict(BRACKET_CERTIFICATE_SEARCH if certificate_search is None else certificate_search)
    families = list(families)
    fam, d, upper, searches, working, bisected = _search_end(controller, families, gains, ceiling, known_ok,
                                                             known_family, rel_tol, max_searches, say, search)
    if d is None:
        return ProvenEnd(None, fam, f"no proof: {upper}", searches=searches)
    hi, lo, best, proofs, hi_tried = None, None, None, 0, True
    start = d
    if bisected:   # where the bisection ends the search only just succeeds, and a proof rarely holds there:
        hi, hi_tried, d = d, False, d / (1 + 2 * rel_tol)      # start one step below, bisect up to it
    while proofs < max_proofs:          # step down from the search's end until a proof holds
        if floor is not None and d <= floor:
            break
        say(f"bracket: interval proof at Delta {d:.5g} ({fam})")
        cs, pr = _proof_at(controller, fam, gains, d, budget, cert, working)
        proofs, searches = proofs + 1, searches + 1
        working = _working(cs, working)
        if pr is not None and pr.proven:
            lo, best = d, (cs, pr)
            break
        hi, hi_tried, d = d, True, d / (1 + 2 * rel_tol)
    if best is None:
        down = f"down to {d:.6g}" if floor is None or d > floor else f"down to the Delta proven before, {floor:.6g}"
        return ProvenEnd(None, fam, f"no proof in {proofs} attempts from Delta {start:.6g} {down} "
                                    f"(budget {budget.describe()}); {upper}", searches=searches, proofs=proofs)
    while hi is not None and hi / lo > 1 + rel_tol and proofs < max_proofs:
        mid = float(np.sqrt(lo * hi))
        say(f"bracket: interval proof at Delta {mid:.5g} ({fam})")
        cs, pr = _proof_at(controller, fam, gains, mid, budget, cert, working)
        proofs, searches = proofs + 1, searches + 1
        working = _working(cs, working)
        if pr is not None and pr.proven:
            lo, best = mid, (cs, pr)
        else:
            hi, hi_tried = mid, True
    not_above = (f"no proof at {hi:.6g} (budget {budget.describe()})" if hi is not None and hi_tried else
                 f"{upper} (no proof tried above {lo:.6g}: within {rel_tol:.0%} of the search's end)"
                 if hi is not None else upper)
    basis = (f"interval proof at Delta {lo:.6g} on {best[1].n_boxes} boxes (family {fam}); {not_above}; "
             f"{searches} searches, {proofs} proofs")
    return _proven(best[0], best[1], lo, fam, basis, searches, proofs)


def refuted_end(controller: str, gains: dict, rel_tol: float = BRACKET_REL_TOL,
                say: Optional[Callable[[str], None]] = None):
    """(Delta_r, refuted_by, basis, witness): the smallest refuted Delta found.

    The necessary condition refutes Delta = k3 exactly; below it a witness is searched
    (:func:`.witness_search.smallest_refuted_delta`) between k3 / 100 and k3.  A witness at
    k3 / 100 makes that the refuted end (it is an upper bound of the true threshold either way).
    """
    from .witness_search import smallest_refuted_delta

    say = say or (lambda msg: None)
    k3 = gains["k3"]
    lo = k3 * BRACKET_WITNESS_RANGE
    say(f"bracket: divergence witness between Delta {lo:.4g} and k3 = {k3:g}")
    value, witness, basis = smallest_refuted_delta(controller, gains, lo, k3, rel_tol=rel_tol)
    if value is not None and witness is not None and value < k3:
        return value, "witness", basis, witness
    exact = (f"at Delta = k3 = {k3:g}, d f/dt = Delta*sign(e3) gives d|e3|/dt >= 0: e3 never converges "
             f"(exact); {basis}")
    return float(k3), "necessary condition", exact, None


def bracket_joint(controller: str, gains: dict, families, known_ok: Optional[float] = None,
                  known_family: Optional[str] = None, rel_tol: float = BRACKET_REL_TOL,
                  say: Optional[Callable[[str], None]] = None) -> Bracket:
    """The :class:`Bracket` of one joint (gains k1, k2, k3 in the units of Delta).

    The two ends are independent computations: the proven end below k3 (which is refuted exactly;
    ``families`` cheapest first, see :func:`largest_proven_delta`) and the refuted end
    (:func:`refuted_end`).  A proven end at or above a witness's refuted end would be a contradiction;
    ``check`` refuses such a bracket.
    """
    gains = {k: float(gains[k]) for k in ("k1", "k2", "k3")}
    families = [families] if isinstance(families, str) else list(families)
    proven = largest_proven_delta(controller, families, gains, gains["k3"], known_ok, known_family, rel_tol,
                                  say=say)
    value, by, basis, witness = refuted_end(controller, gains, rel_tol, say)
    return Bracket(proven, value, by, basis, witness)


def proven_at_asked(end: ProvenEnd, controller: str, gains: dict, families, delta: Optional[float],
                    certificate_search: Optional[dict] = None,
                    budget: ProofBudget = ProofBudget(max_boxes=BRACKET_PROOF_MAX_BOXES)) -> ProvenEnd:
    """``end``, or a proof at the Delta asked ``delta`` when that lies above ``end`` and below k3.

    The bisection of :func:`largest_proven_delta` resolves the proven end to ``rel_tol``; a Delta the
    user asks for can lie inside that last step, or beyond a proof that failed within its budget
    with the coefficients of a nearby Delta.  One certificate search at ``delta`` itself (family of
    ``end``, else the richest) and its interval proof settle it; a proof there proves every smaller
    Delta, so it becomes the proven end.  Without one, ``end`` stands and its basis says so.
    """
    if delta is None or not delta < gains["k3"] or (end.delta is not None and delta <= end.delta):
        return end
    fam = end.family or list(families)[-1]
    cert = dict(BRACKET_CERTIFICATE_SEARCH if certificate_search is None else certificate_search)
    cs, pr = _proof_at(controller, fam, gains, float(delta), budget, cert)
    if pr is None or not pr.proven:
        why = "no coefficients found" if pr is None else f"no proof within the budget ({budget.describe()})"
        return replace(end, basis=f"{end.basis}; at the Delta asked, {delta:.6g}: {why}",
                       searches=end.searches + 1, proofs=end.proofs + (pr is not None))
    basis = (f"interval proof at the Delta asked, {delta:.6g}, on {pr.n_boxes} boxes (family {fam}); "
             f"the bisection: {end.basis}")
    return _proven(cs, pr, delta, fam, basis, end.searches + 1, end.proofs + 1)


def _end_job(end: str, controller: str, gains: dict, families, search=None, certificate_search=None,
             asked=None):
    """One end of one joint's bracket (the unit of parallel work of :func:`bracket_gains`)."""
    if end == "proven":
        found = largest_proven_delta(controller, families, gains, gains["k3"], search=search,
                                     certificate_search=certificate_search)
        return proven_at_asked(found, controller, gains, families, asked, certificate_search)
    return refuted_end(controller, gains)


def bracket_gains(gainset, joints=None, family: str = "auto", executor=None, workers=None,
                  progress: Optional[Callable[[int, int], None]] = None, search: Optional[dict] = None,
                  certificate_search: Optional[dict] = None, asked=None) -> list:
    """Brackets of the ``joints`` (1-based; default all) of a :class:`exo_verify.gains.GainSet`,
    in joint order; the two ends of every joint are independent jobs run in parallel (the same result
    on any pool; the proven ends, the longer ones, are queued first).

    ``family``: a family name, or ``auto`` for the ladder of :data:`~exo_verify.defaults.FAMILY_ORDER`.
    ``search``, ``certificate_search``: the options of the proven ends' searches (see
    :func:`largest_proven_delta`).  ``asked``: the Delta asked per joint of ``joints`` (rad/s^3, or
    None): where one lies above a proven end and below k3, a proof is tried there
    (:func:`proven_at_asked`).
    """
    from ..parallel import run_jobs
    from .deltas import check_range

    fams = families_for(family)
    joints = list(range(1, gainset.n_joints + 1)) if joints is None else list(joints)
    for j in joints:   # gains normalised to Delta = k3 / 2 must be in the supported range
        g = gainset.joint(j - 1)
        check_range(gainset.controller, g, float(g["k3"]) / 2, j)
    gains = [{k: float(v) for k, v in gainset.joint(j - 1).items()} for j in joints]
    asked = [None] * len(joints) if asked is None else [None if a is None else float(a) for a in asked]
    jobs = [(end, gainset.controller, g, fams, search, certificate_search, a) for end in ("proven", "refuted")
            for g, a in zip(gains, asked)]
    ends = run_jobs(_end_job, jobs, executor=executor, workers=workers, progress=progress)
    n = len(joints)
    return [Bracket(ends[i], *ends[n + i]) for i in range(n)]
