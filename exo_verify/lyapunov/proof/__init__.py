"""The interval proof: V > 0 and worst-case V-dot < 0 on a homogeneous section, rigorously.

Modules, in the order a proof uses them:

* :mod:`.field` -- V, nominal V-dot and dV/de3 of the candidate as polynomials in signed roots,
  from the exact algebra of :mod:`exo_verify.lyapunov.vdot` (structural checks included);
* :mod:`exo_verify.intervals` -- interval arithmetic with outward rounding, vectorised over boxes;
* :mod:`.enclosure` -- rigorous enclosures of V and the worst-case V-dot on batches of boxes;
* :mod:`.branch_and_bound` -- the proof itself, with a deterministic budget.

    from exo_verify.lyapunov.proof import prove, ProofBudget
    res = prove("dic", gains, delta, terms, coefficients, ProofBudget(max_boxes=10**6))
"""

from .branch_and_bound import SPLIT_RULES, ProofBudget, ProofResult, check_split, enclose_boxes, prove, section

__all__ = ["SPLIT_RULES", "ProofBudget", "ProofResult", "check_split", "enclose_boxes", "prove", "section"]
