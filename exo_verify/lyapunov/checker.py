"""Re-verification of a certificate file: the last stage, and the one a third party runs.

:func:`check` ignores the proof fields a certificate records and re-runs the interval proof of
:mod:`.proof` on the exact coefficients of every entry; a recorded margin that the re-run does
not reproduce is reported as a problem.  The re-run shares the prover's code (and therefore its
derivation of V-dot from :mod:`exo_verify.controllers`); it shares nothing with the LP search or
the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional

from ..defaults import CHECK_MARGIN_RTOL
from .proof import ProofBudget, ProofResult, prove


@dataclass
class CheckedJoint:
    """One certificate entry, the re-run proof and the problem found (None: proven)."""

    entry: dict
    result: ProofResult
    problem: Optional[str]

    @property
    def ok(self) -> bool:
        return self.problem is None


def check(entries, budget: ProofBudget = ProofBudget()) -> List[CheckedJoint]:
    """Re-prove every entry of :func:`exo_verify.lyapunov.certificate.read_certificate`."""
    out = []
    for ent in entries:
        res = prove(ent["controller"], ent["gains"], ent["delta"], ent["terms"], ent["coefficients"], budget)
        problem = None
        rec = ent["proof"]
        if not res.proven:
            problem = "not proven"
        elif rec is not None and rec.proven and math.isfinite(rec.margin) \
                and rec.margin > res.margin * (1 + CHECK_MARGIN_RTOL):
            problem = f"recorded margin {rec.margin:.6g} not reproduced (re-proven margin {res.margin:.6g})"
        out.append(CheckedJoint(ent, res, problem))
    return out
