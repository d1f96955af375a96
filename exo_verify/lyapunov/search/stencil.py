"""Local refinement of the exchange loop's worst states by a shrinking stencil (no NLP solver).

The exchange loop refines its worst sample states before adding them to the working set: on the
face of the unit cube a state lies on, it moves the two free coordinates to a local minimum of V
(kind "V") or a local maximum of the worst-case V-dot with one sign of dV/de3 (kinds "W+", "W-").
:func:`.exchange.local_worst` does it with IPOPT, one solve per state.  :func:`stencil_worst`
does it for all states at once, by a compass search: each iteration evaluates a 5 x 5 stencil of
offsets (-r, -r/2, 0, r/2, r in each free coordinate, clipped to the face) around every state
in one batch of term rates.  A state moves to its best stencil point when that is strictly better
than the centre and keeps its radius r; otherwise it stays and halves r.  It is done when r falls
below 1/4096 (from 1/8), or after 60 iterations.  A state never gets worse, and the strict
decrease rules out cycles.

It is a different local search from IPOPT's, so it may find other worst states.  Used only where
that is harmless: the fast search of a map point or a synthesis candidate (``point_verdict.FAST_SEARCH``),
whose converged certificates count only when their interval proof succeeds (``docs/map.md``).
"""

from __future__ import annotations

import numpy as np

from .family import Family, evaluate_rates
from .sampling import SWITCHING_COORD, face_states, regularise

#: offsets of one stencil level, in units of its radius (the centre included)
_STEPS = np.array([(a, b) for a in (-1.0, -0.5, 0.0, 0.5, 1.0) for b in (-1.0, -0.5, 0.0, 0.5, 1.0)])
_CENTRE = 12            # the row (0, 0) of _STEPS


def stencil_worst(fam: Family, k, delta: float, w: np.ndarray, starts: np.ndarray, kind: str,
                  radius: float = 0.125, smallest: float = 1.0 / 4096, iterations: int = 60) -> np.ndarray:
    """Refined states (P, 3) from ``starts`` (see the module docstring), as :func:`.exchange.local_worst`."""
    X, face = face_states(fam.controller, starts)
    n, m = X.shape[0], _STEPS.shape[0]
    if n == 0:
        return np.zeros((0, 3))
    sc = SWITCHING_COORD[fam.controller]
    free = np.array([[c for c in range(3) if c != f] for f in face])          # (n, 2)
    lower = np.where(free == sc, 0.0, -1.0)
    sign = 1.0 if kind == "W+" else -1.0
    r = np.full(n, float(radius))
    for _ in range(iterations):
        act = np.nonzero(r >= smallest)[0]
        if act.size == 0:
            break
        cand = _stencil(X[act], free[act], lower[act], r[act])
        T, Td, G = evaluate_rates(fam, cand, k)
        cost = (T @ w if kind == "V" else -(Td @ w + sign * delta * (G @ w))).reshape(act.size, m)
        best = np.argmin(cost, axis=1)
        better = cost[np.arange(act.size), best] < cost[:, _CENTRE]
        moved = act[better]
        X[moved] = cand.reshape(act.size, m, 3)[np.nonzero(better)[0], best[better]]
        r[act[~better]] *= 0.5
    return regularise(fam.controller, X)


def _stencil(X, free, lower, r):
    """The 5 x 5 stencil points (n * 25, 3) of states X (n, 3) with free coordinates ``free`` (n, 2),
    their lower bounds ``lower`` (n, 2) (upper bound 1) and radii r (n,)."""
    n, m = X.shape[0], _STEPS.shape[0]
    cand = np.repeat(X, m, axis=0)
    rows = np.arange(n * m)
    for q in range(2):
        moved = np.repeat(X[np.arange(n), free[:, q]], m) + np.repeat(r, m) * np.tile(_STEPS[:, q], n)
        cand[rows, np.repeat(free[:, q], m)] = np.clip(moved, np.repeat(lower[:, q], m), 1.0)
    return cand
