"""Certified-region maps by blocks: one certificate proven at a block's corners holds inside it.

For fixed gains k the worst-case V-dot of a fixed V is a sum of terms each affine in k: the
closed loop (23) of DIC is affine in (k1, k2, k3), and (14) of 3-STA in the verifier's
coordinates (e1, psi, e3) is affine in (k1, k3) at a fixed k2 (psi depends on k2).  So for any
state x, switching-sign value, element of V's generalised gradient and disturbance rate,
V-dot(x; k) at a convex combination k = sum l_i k_i of gains is the same combination of the
V-dot(x; k_i).  If one V is proven (interval proof: V > 0 and worst-case V-dot < 0 on the
section, which depends on Delta only) at every corner of a rectangle of (k1, k2) (DIC) or of a
segment of k1 at one k2 (3-STA), it is proven at every gain set inside (docs/map.md).

:func:`block_map` uses this on the grid: a quadtree of index blocks, each evaluated at its
corners by the per-point procedure (:func:`.point_verdict.map_job`); a block whose corners are
all proven by one family is tried with the corners' certificates (the proof of one corner's
coefficients at the other corners, :func:`cross_prove_job`); if one holds at all of them
every grid point of the block is "proven" with that family and no further work; otherwise
the block is split.  Points not covered by a proven block get the per-point procedure, so
the map can only prove more points than point by point, never fewer.
"""

from __future__ import annotations

from typing import Dict, List, Optional, Tuple

import numpy as np

from ..parallel import run_jobs

#: a certificate common to a block's corners is searched only for blocks at least this many grid steps
#: long: below, the points it would spare cost less than the search
COMMON_MIN_STEPS = 4

Block = Tuple[int, int, int, int]          # (i0, i1, j0, j1): rows k2[i0..i1], columns k1[j0..j1]


def cross_prove_job(controller: str, corners: list, k3: float, delta: float, certificates: list,
                    family: str, common: bool = False, strategy: Optional[str] = None):
    """The certificate proven at every corner (k1, k2), or None (a picklable job): the index of the
    first corner certificate that holds at all corners, else (with ``common``) a certificate
    (terms, coefficients) searched for all corners at once and proven at each, else None.

    ``certificates``: (corner index it came from, terms, coefficients, boxes of its own proof), all of
    ``family``; each proof at a corner has the budget of :func:`.point_verdict.prove_neighbour`.
    """
    from ..lyapunov import search_common_certificate
    from .point_verdict import prove_neighbour

    gains = [{"k1": k1, "k2": k2, "k3": k3} for k1, k2 in corners]
    for idx, (own, terms, coeffs, boxes) in enumerate(certificates):
        if all(c == own or prove_neighbour(controller, family, g, delta, terms, coeffs, boxes, strategy) is not None
               for c, g in enumerate(gains)):
            return idx
    if not common:
        return None
    cert = search_common_certificate(controller, family, gains, delta)
    boxes = max(int(c[3]) for c in certificates)
    if cert is not None and all(prove_neighbour(controller, family, g, delta, cert[0], cert[1], boxes, strategy)
                                is not None for g in gains):
        return cert
    return None


def corners(block: Block) -> List[Tuple[int, int]]:
    i0, i1, j0, j1 = block
    return sorted({(i0, j0), (i0, j1), (i1, j0), (i1, j1)})


def split(block: Block, rows_affine: bool) -> List[Block]:
    """Halve a block along each side longer than one step (along k1 only unless ``rows_affine``)."""
    i0, i1, j0, j1 = block
    iv = [(i0, (i0 + i1) // 2), ((i0 + i1) // 2, i1)] if (rows_affine and i1 - i0 >= 2) else [(i0, i1)]
    jv = [(j0, (j0 + j1) // 2), ((j0 + j1) // 2, j1)] if j1 - j0 >= 2 else [(j0, j1)]
    return [(a, b, c, d) for a, b in iv for c, d in jv]


def initial_blocks(n1: int, n2: int, rows_affine: bool) -> List[Block]:
    """The whole grid (DIC), or one segment per row of k2 (3-STA)."""
    if rows_affine:
        return [(0, n2 - 1, 0, n1 - 1)]
    return [(i, i, 0, n1 - 1) for i in range(n2)]


class BlockMap:
    """Verdicts of a grid computed by blocks (see the module docstring)."""

    def __init__(self, controller, k1, k2, k3, delta, families, use_proof, refute, executor, progress,
                 strategy: Optional[str] = None):
        self.controller, self.k1, self.k2, self.k3, self.delta = controller, k1, k2, float(k3), float(delta)
        self.strategy = strategy      # the name of the point strategy every job gets
        self.families, self.use_proof, self.refute = tuple(families), use_proof, refute
        self.executor, self.progress = executor, progress
        self.results: Dict[Tuple[int, int], dict] = {}
        self.total = len(k1) * len(k2)
        self.hints: Dict[Tuple[int, int], dict] = {}
        self.refuters: Dict[Tuple[int, int], dict] = {}
        self.n_cross = 0
        self.n_common = 0
        self.n_block_points = 0
        self.n_hinted = 0

    def _tick(self):
        if self.progress:
            self.progress(len(self.results), self.total)

    def point_job(self, i, j):
        return (self.controller, float(self.k1[j]), float(self.k2[i]), self.k3, self.delta, self.families,
                self.use_proof, self.refute, self.hints.get((i, j)), self.refuters.get((i, j)), True, self.strategy)

    def hint(self, parent: Block, points) -> None:
        """Give the points the certificates of ``parent``'s proven corners (by family) to try first, and
        the states on which a family has no certificate at any point evaluated in ``parent`` (by
        family) to test first."""
        certs: dict = {}
        dead: dict = {}
        for c in corners(parent):
            r = self.results.get(c, {})
            if r.get("verdict") == "proven" and r.get("coefficients") is not None:
                certs.setdefault(r["family"], []).append((r["terms"], r["coefficients"], r.get("boxes") or 0))
        i0, i1, j0, j1 = parent
        for c in sorted(self.results):
            if i0 <= c[0] <= i1 and j0 <= c[1] <= j1:
                for fam, states in (self.results[c].get("infeasible_on") or {}).items():
                    dead.setdefault(fam, []).extend(states)
        dead = {f: np.unique(np.asarray(v, float), axis=0).tolist() for f, v in dead.items()}
        for p in points:
            if certs:
                self.hints.setdefault(p, certs)
            if dead:
                self.refuters.setdefault(p, dead)

    def evaluate(self, points) -> None:
        """The per-point procedure at every point not yet known."""
        from .point_verdict import map_job

        todo = sorted(set(points) - set(self.results))
        if not todo:
            return
        res = run_jobs(map_job, [self.point_job(i, j) for i, j in todo], self.executor)
        for p, r in zip(todo, res):
            self.results[p] = r
            self.n_hinted += bool(r.get("hinted"))
        self._tick()

    def candidate(self, block: Block):
        """(family, certificates) when every corner is proven by one family, else None."""
        cs = corners(block)
        rs = [self.results[c] for c in cs]
        fams = {r["verdict"] == "proven" and r.get("family") for r in rs}
        if len(fams) != 1 or not next(iter(fams)) or any(r.get("coefficients") is None for r in rs):
            return None
        certs = [(n, rs[n]["terms"], rs[n]["coefficients"], rs[n].get("boxes") or 0) for n in range(len(cs))]
        return next(iter(fams)), certs

    def fill(self, block: Block, family: str, source) -> None:
        i0, i1, j0, j1 = block
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                if (i, j) not in self.results:
                    self.results[(i, j)] = {"verdict": "proven", "family": family, "block": source}
                    self.n_block_points += 1

    def run(self, rows_affine: bool) -> None:
        blocks = initial_blocks(len(self.k1), len(self.k2), rows_affine)
        while blocks:
            self.evaluate([c for b in blocks for c in corners(b)])
            open_blocks = [b for b in blocks if any((i, j) not in self.results for i in range(b[0], b[1] + 1)
                                                    for j in range(b[2], b[3] + 1))]
            tries = [(b, self.candidate(b)) for b in open_blocks]
            tries = [(b, c) for b, c in tries if c is not None]
            jobs = [(self.controller, [(float(self.k1[j]), float(self.k2[i])) for i, j in corners(b)], self.k3,
                     self.delta, c[1], c[0], rows_affine and max(b[1] - b[0], b[3] - b[2]) >= COMMON_MIN_STEPS,
                     self.strategy)
                    for b, c in tries]
            self.n_cross += len(jobs)
            won = dict(zip([b for b, _ in tries], run_jobs(cross_prove_job, jobs, self.executor))) if jobs else {}
            nxt = []
            for b in open_blocks:
                if won.get(b) is not None:
                    fam, certs = dict(tries)[b]
                    src = {"corners": [list(c) for c in corners(b)]}
                    if isinstance(won[b], int):
                        src["certificate_of"] = list(corners(b)[certs[won[b]][0]])
                    else:
                        src["common_certificate"] = {"terms": won[b][0], "coefficients": won[b][1]}
                        self.n_common += 1
                    self.fill(b, fam, src)
                    self._tick()
                elif b[1] - b[0] >= 2 or b[3] - b[2] >= 2:
                    subs = split(b, rows_affine)
                    self.hint(b, [c for sb in subs for c in corners(sb)])
                    nxt.extend(subs)
                else:
                    rest = [(i, j) for i in range(b[0], b[1] + 1) for j in range(b[2], b[3] + 1)]
                    self.hint(b, rest)
                    self.evaluate(rest)
            blocks = sorted(set(nxt))


def block_map(controller, k1, k2, k3, delta, families, use_proof, refute, executor=None, progress=None,
              strategy: Optional[str] = None) -> BlockMap:
    """Verdicts on the grid k1 (n1) x k2 (n2) by blocks; ``results[(i, j)]`` at (k1[j], k2[i])."""
    from ..lyapunov.search.constraints import AFFINE_IN_GAINS
    from ..parallel import default_workers, local_pool, stop_pool

    own = executor is None and default_workers() > 1
    pool = local_pool(default_workers()) if own else executor
    failed = True
    try:
        bm = BlockMap(controller, k1, k2, k3, delta, families, use_proof, refute, pool, progress, strategy)
        bm.run(rows_affine=controller in AFFINE_IN_GAINS)
        failed = False
    finally:
        if own:   # after a failure or Ctrl-C the jobs still running are not waited for
            stop_pool(pool, terminate=failed)
    return bm
