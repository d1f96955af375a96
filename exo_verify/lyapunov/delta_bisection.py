"""The largest Delta at which the certificate search succeeds, by bisection in log Delta (numerical
level): the ``largest certifiable Delta`` of a report and the search behind a bracket's proven end
(:mod:`.bracket`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..defaults import LARGEST_DELTA_MAX_SEARCHES, LARGEST_DELTA_REL_TOL
from .certify import search_coefficients


@dataclass(frozen=True)
class LargestDelta:
    """Largest Delta at which the search succeeds (None: none found) and how it was found."""

    value: Optional[float]
    basis: str
    fails_at: Optional[float] = None     # smallest Delta at which the search was seen to fail (or k3)
    searches: int = 0
    working: Optional[np.ndarray] = None  # the working set of the search that succeeded at ``value``


def largest_delta(controller: str, family: str, gains: dict, known_ok: Optional[float] = None,
                  known_bad: Optional[float] = None, rel_tol: float = LARGEST_DELTA_REL_TOL,
                  max_evals: int = LARGEST_DELTA_MAX_SEARCHES, search_options: Optional[dict] = None) -> LargestDelta:
    """Largest Delta for which the LP + exchange search succeeds (bisection in log Delta).

    Feasibility is monotone in Delta (the worst-case V-dot grows with Delta).  The upper
    end starts at the necessary bound k3.  Numerical level, not proven.  ``search_options`` go to
    every search (:func:`.certify.search_coefficients`); each search starts from the working set of
    the last one that succeeded.
    """
    opts = dict(search_options or {})
    hi = min(known_bad or gains["k3"], gains["k3"])
    lo, working, evals = known_ok, None, 0
    if lo is None:
        cand = hi / 4
        while evals < 4 and cand > hi * 1e-4:
            _, r = search_coefficients(controller, family, gains, cand, working, **opts)
            evals += 1
            if r.feasible:
                lo, working = cand, r.working
                break
            hi, cand = cand, cand / 8
        if lo is None:
            return LargestDelta(None, f"no Delta >= {cand:.3g} found certifiable with family {family} "
                                      f"({evals} searches)", hi, evals)
    while hi / lo > 1 + rel_tol and evals < max_evals:
        mid = float(np.sqrt(lo * hi))
        _, r = search_coefficients(controller, family, gains, mid, working, **opts)
        evals += 1
        if r.feasible:
            lo, working = mid, r.working
        else:
            hi = mid
    return LargestDelta(lo, f"bisection in Delta: LP+exchange succeeds at {lo:.4g}, fails (or necessary bound) at "
                            f"{hi:.4g} (family {family}, {evals} searches; numerical level, not proven)", hi, evals,
                        working)
