"""The independent dense re-check of found coefficients (sampled evidence, NOT a proof).

A grid of another resolution and offset than the search's, fresh random points (another seed)
and local maximisation from the worst of them.  Violating points go back into the search's
working set; a pass makes a verdict "numerically verified", which never counts as proven.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .exchange import local_worst
from .family import Family, evaluate_rates, margins
from .sampling import cube_grid, random_face_points


@dataclass
class DenseCheck:
    """Sampled evidence on a grid the search never saw (NOT a proof)."""

    passed: bool
    n_points: int
    min_v: float
    max_vdot: float
    worst_point: list           # x-coordinates of the worst (largest) V-dot
    violators: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # unit-cube points


def dense_check(fam: Family, k, delta: float, w: np.ndarray, n: int = 57, n_random: int = 20000,
                seed: int = 12345, local: bool = True) -> DenseCheck:
    """Re-check V > 0 and worst-case V-dot < 0 on a shifted grid (``n`` steps per unit, offset
    by half a step: different resolution and offset from the search grids) plus random points
    (``seed``) and local maximisation from its worst points."""
    rng = np.random.default_rng(seed)
    X = np.vstack([cube_grid(fam.controller, n, shift=0.5), cube_grid(fam.controller, 7),
                   random_face_points(fam.controller, n_random, rng)])
    V, W = margins(fam, X, k, delta, w)
    if local:
        starts = X[np.argsort(-W)[:4]]
        G = evaluate_rates(fam, starts, k)[2] @ w
        loc = [local_worst(fam, k, delta, w, X[np.argsort(V)[:4]], "V")]
        for sig, kind in ((1, "W+"), (-1, "W-")):
            st = starts[np.sign(G) == sig]
            if len(st):
                loc.append(local_worst(fam, k, delta, w, st, kind))
        loc = np.vstack(loc)
        if len(loc):
            lv, lw = margins(fam, loc, k, delta, w)
            X, V, W = np.vstack([X, loc]), np.concatenate([V, lv]), np.concatenate([W, lw])
    i = int(np.argmax(W))
    score = np.maximum(-V, W)
    worst = np.argsort(-score)[:40]
    return DenseCheck(bool(V.min() > 0 and W.max() < 0), int(X.shape[0]), float(V.min()), float(W.max()),
                      [float(v) for v in X[i] * fam.scale], X[worst[score[worst] >= 0]])
