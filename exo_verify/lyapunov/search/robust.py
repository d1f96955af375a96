"""One set of coefficients for several gain sets at once: the LP + exchange loop with the rows of
every gain set stacked (evidence, not a proof).

For DIC the worst-case V-dot of a fixed V is affine in the gains (docs/map.md), so coefficients
that work at the four corners of a rectangle of (k1, k2) work inside it; the map by blocks
(:mod:`exo_verify.synthesis.region_blocks`) asks this search for such coefficients when no
corner's own certificate holds at the other corners, and proves them at every corner.

The loop is the one of :mod:`.exchange` without its IPOPT refinement and scale adaptation: each
round solves the LP of :mod:`.lp` on the working set (V >= t at each state, worst-case V-dot
<= -t at each state and gain set), evaluates the fine grid and fresh random states at every
gain set, and adds the worst violators, until none violates or the LP has no positive margin.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .exchange import T_INFEASIBLE, SearchResult, initial_working_set, worst_violators
from .family import Family, evaluate_rates
from .lp import solve_lp
from .sampling import cube_grid, random_face_points


def _stacked(fam: Family, X: np.ndarray, ks: Sequence) -> tuple:
    """(T, Tdot, G) of X at every gain set, stacked along the rows (gain set by gain set)."""
    parts = [evaluate_rates(fam, X, k) for k in ks]
    return tuple(np.vstack([p[i] for p in parts]) for i in range(3))


def search_many(fam: Family, ks: Sequence, delta: float = 1.0, fine_n: int = 36, max_rounds: int = 12,
                add_per_round: int = 60, n_random: int = 3000, seed: int = 1) -> SearchResult:
    """Coefficients w of ``fam`` with V > 0 and worst-case V-dot < 0 on the samples at every gain set
    of ``ks`` (each [k1, k2, k3]); ``fam.scale`` fixes the states, the same at every gain set."""
    rng = np.random.default_rng(seed)
    X = initial_working_set(fam.controller)
    fine = cube_grid(fam.controller, fine_n, shift=0.0)
    fine_rates = _stacked(fam, fine, ks)
    t, w = -np.inf, np.zeros(len(fam.terms))
    for rnd in range(1, max_rounds + 1):
        t, w, _ = solve_lp(fam, _stacked(fam, X, ks), delta)
        if not t > T_INFEASIBLE:
            return SearchResult(False, t, w, rnd, X.shape[0], "no positive margin at all gain sets",
                                working=X, lp_infeasible=True)
        P = np.vstack([fine, random_face_points(fam.controller, n_random, rng)])
        rand = _stacked(fam, P[fine.shape[0]:], ks)
        T, Td, G = (np.vstack([a, b]) for a, b in zip(fine_rates, rand))
        n_f = fine.shape[0]
        # rows are gain set by gain set: fine block of every gain set, then random block of every gain set
        states = np.vstack([np.tile(fine, (len(ks), 1)), np.tile(P[n_f:], (len(ks), 1))])
        V, W = T @ w, Td @ w + delta * np.abs(G @ w)
        new = worst_violators(states, V, W, t, add_per_round)
        if new.shape[0] == 0:
            return SearchResult(True, t, w, rnd, X.shape[0], "exchange loop converged at every gain set",
                                float(V.min()), float(W.max()), working=X)
        X = np.unique(np.vstack([X, new]), axis=0)
    return SearchResult(False, t, w, max_rounds, X.shape[0],
                        f"exchange loop did not converge in {max_rounds} rounds", working=X)
