"""Certified-region maps in the (k1, k2) plane at a fixed k3 and Delta.

Every grid point is verified with :func:`exo_verify.lyapunov.verify_joint`, family by
family in the order given (smallest first); a point takes the verdict level of the first
family that certifies it ("proven", or "numerically verified" when the proof fails or is
switched off), else "not certified" -- or "refuted" when the witness search is requested
(``refute=True``) and confirms a divergence (:mod:`exo_verify.lyapunov.witness_search`).  Points are independent jobs
(:mod:`exo_verify.parallel`).

The paper's Table 1 points are drawn where the exact scaling law puts them: a paper joint
(k1, k2, k3) is equivalent to the map's plane when its Delta is ``Delta_p = k3 * Delta /
k3_map`` (same k3/Delta); its marker sits at the scaled (k1, k2) and is labelled with that
Delta_p, so a marker inside the certified region means "these paper gains are certified at
Delta_p" (exact correspondence, no approximation).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import List, Optional, Sequence

import numpy as np

from ..lyapunov import scaling
from ..parallel import run_jobs

#: a neighbour's certificate tried at a grid point may examine at most this many times the boxes its
#: own proof needed (a budget in work, so the verdicts do not depend on the machine)
CROSS_PROOF_FACTOR = 4

#: options of the map's first search at a point (:func:`exo_verify.lyapunov.search.search`): in
#: stages (the first stage on a grid of 18 steps, the fine grid of 36 from the switch to the
#: refinement on), its LP re-solved from the last round's basis (HiGHS), its worst states refined
#: by the batched stencil instead of IPOPT;
#: ``EXO_VERIFY_UNSTAGED_MAP=1`` runs the default search instead (the benchmarks' baseline; read in
#: each job, so it reaches worker processes however they are started)
FAST_SEARCH = {"staged": True, "lp": "highs", "refine": "stencil", "stage_grid_n": 18}

#: the split rule of the map's interval proofs (:func:`exo_verify.lyapunov.proof.prove`): halve a box
#: along the side where V and V-dot vary most (2-5x fewer boxes at the region's edge than the widest
#: side, the default of ``exo-verify``); ``EXO_VERIFY_UNSTAGED_MAP=1`` gives the default rule as well
MAP_PROOF_SPLIT = "smear"


def _baseline() -> bool:
    return os.environ.get("EXO_VERIFY_UNSTAGED_MAP", "") == "1"


def fast_search_options() -> dict:
    """:data:`FAST_SEARCH`, or no options when ``EXO_VERIFY_UNSTAGED_MAP=1``."""
    return {} if _baseline() else dict(FAST_SEARCH)


def map_proof_split() -> str:
    """:data:`MAP_PROOF_SPLIT`, or the default rule when ``EXO_VERIFY_UNSTAGED_MAP=1``."""
    from ..defaults import PROOF_SPLIT

    return PROOF_SPLIT if _baseline() else MAP_PROOF_SPLIT


def _fast_proof(controller: str, gains: dict, delta: float, family: str, keep_states: bool = False):
    """The family's search (in stages, its LP warm-started, its refinement batched:
    :func:`fast_search_options`), its coefficients rounded to exact ones, then straight to the
    interval proof.

    When the proof succeeds the dense re-check that :func:`verify_joint` runs first is
    redundant (the proof covers the whole cube), so a map skips it; anything not proven this
    way goes through the full :func:`verify_joint` path, so verdicts agree with ``exo-verify``.
    Returns (status, detail): status "proven" with the certificate (terms, coefficients, proof
    boxes); "infeasible" (the search's LP has no positive margin on its working set: the
    family cannot certify this point) with the few states that carry it when ``keep_states``
    (:func:`exo_verify.lyapunov.infeasible_states`; else or when there are none, None); or "open"
    with None (the necessary condition fails, the search did not converge within its rounds, or
    the proof failed: :func:`verify_joint` decides).
    """
    from ..lyapunov import (exact_coefficients, infeasible_states, necessary_condition, prove_certificate,
                            search_coefficients)

    if not necessary_condition(gains, delta)[0]:
        return "open", None
    fam_n, res = search_coefficients(controller, family, gains, delta, **fast_search_options())
    if res.lp_infeasible:
        return "infeasible", infeasible_states(controller, gains, delta, fam_n, res) if keep_states else None
    if not res.feasible:                # e.g. not converged within its rounds: verify_joint decides
        return "open", None
    coeffs, _, sign_ok = exact_coefficients(controller, family, fam_n.terms, gains, delta, fam_n, res.w)
    if not sign_ok:
        return "open", None
    proof, _ = prove_certificate(controller, gains, delta, fam_n.terms, coeffs, split=map_proof_split(),
                                 record=False)
    if proof is not None and proof.proven:
        return "proven", (list(fam_n.terms), list(coeffs), proof.n_boxes)
    return "open", None


def _proven(family, terms, coeffs, boxes) -> dict:
    return {"verdict": "proven", "family": family, "terms": terms, "coefficients": coeffs, "boxes": boxes}


def prove_neighbour(controller: str, family: str, gains: dict, delta: float, terms, coeffs, boxes: int) -> Optional[int]:
    """Boxes of the interval proof of a neighbour's certificate (of ``family``) at ``gains``, or None
    when it is not proven within CROSS_PROOF_FACTOR times the boxes of the certificate's own proof.

    The proof is not run when the certificate already fails at a sample point
    (:func:`exo_verify.lyapunov.violated_at_samples`): such a proof cannot succeed.
    """
    from ..defaults import PROOF_MAX_BOXES
    from ..lyapunov import prove_certificate, violated_at_samples
    from ..lyapunov.proof import ProofBudget

    if violated_at_samples(controller, family, gains, delta, terms, coeffs):
        return None
    budget = ProofBudget(max_boxes=min(PROOF_MAX_BOXES, CROSS_PROOF_FACTOR * max(int(boxes), 1000)))
    proof, _ = prove_certificate(controller, gains, delta, terms, coeffs, budget, split=map_proof_split(), record=False)
    return proof.n_boxes if proof is not None and proof.proven else None


def _hinted_proof(controller: str, family: str, gains: dict, delta: float, hints: Sequence) -> Optional[tuple]:
    """The first of the neighbours' certificates (terms, coefficients, boxes) proven at ``gains``."""
    for terms, coeffs, boxes in hints:
        n = prove_neighbour(controller, family, gains, delta, terms, coeffs, boxes)
        if n is not None:
            return list(terms), list(coeffs), n
    return None


def _refuted(controller, gains, delta, family, states) -> Optional[list]:
    """The few states on which ``family`` has no certificate at ``gains``, found among a neighbour's
    ``states`` (a list of [x1, x2, x3]), or None when the family's LP has a positive margin there."""
    from ..lyapunov import family_infeasible_on

    if not states:
        return None
    infeasible, S = family_infeasible_on(controller, family, gains, delta, states)
    return S.tolist() if infeasible else None


def map_job(controller: str, k1: float, k2: float, k3: float, delta: float, families: tuple,
            use_proof: bool, refute: bool, hints: Optional[dict] = None,
            refuters: Optional[dict] = None, keep_states: bool = False) -> dict:
    """Verdict of one grid point (a picklable job): ``verdict``, ``family`` and, when proven, the
    certificate (``terms``, ``coefficients``, ``boxes`` of its proof); ``infeasible_on``: family ->
    the few states (normalised coordinates) on which that family was found to have no certificate.

    ``hints``: family -> neighbours' certificates of that family; when the family's turn comes they
    are proven here first (a proof of any certificate at this point is a proof of the point), and
    the family's search runs only when none holds.  ``refuters``: family -> neighbours' states of
    ``infeasible_on``; when the family's LP at this point has no positive margin on them either, the
    family cannot certify this point (the same test as its search's first LP) and is skipped.
    ``keep_states``: also find ``infeasible_on`` where this point's own search fails (a few ms of
    LP each; the map by blocks passes them on to the next points).
    """
    from ..lyapunov import verify_joint

    gains = {"k1": k1, "k2": k2, "k3": k3}
    best = {"verdict": "not certified", "family": None}
    skip_ok = k3 / 4 <= 2 * delta     # verify_joint's fallback (k3/4 at most) cannot run either
    # (states come only from searches past the necessary condition k3 > Delta, which is the same at
    # every point of a map, so skipping families never hides a "refuted" by that condition)
    dead: dict = {}
    for fam in families:
        if use_proof and skip_ok:
            dead[fam] = _refuted(controller, gains, delta, fam, (refuters or {}).get(fam))
            if dead[fam] is not None:
                continue
        hinted = _hinted_proof(controller, fam, gains, delta, (hints or {}).get(fam, ())) if use_proof else None
        if hinted is not None:
            return dict(_proven(fam, *hinted), hinted=True, infeasible_on=_known(dead))
        fast, detail = _fast_proof(controller, gains, delta, fam, keep_states) if use_proof else ("open", None)
        if fast == "proven":
            return dict(_proven(fam, *detail), infeasible_on=_known(dead))
        if fast == "infeasible" and skip_ok:
            dead[fam] = None if detail is None else detail.tolist()
            continue
        rep = verify_joint(controller, gains, delta, 1, fam, use_proof=use_proof,
                           bisect=False, paper=False, refute_sim=False, split=map_proof_split())
        if rep.verdict == "refuted":  # necessary condition
            return {"verdict": "refuted", "family": None}
        if rep.verdict == "proven":
            return dict(_proven(fam, list(rep.terms), list(rep.coefficients), rep.proof.n_boxes),
                        infeasible_on=_known(dead))
        if rep.verdict == "numerically verified" and best["family"] is None:
            best = {"verdict": "numerically verified", "family": fam}
    if best["family"] is None and refute:
        from ..lyapunov.witness_search import search_witness

        if search_witness(controller, gains, delta).witness is not None:   # confirmed with error control
            return {"verdict": "refuted", "family": None}
    return dict(best, infeasible_on=_known(dead))


def _known(dead: dict) -> dict:
    return {f: s for f, s in dead.items() if s is not None}


@dataclass
class RegionMap:
    """Verdicts on a (k1, k2) grid: ``verdicts[i][j]`` at (k1[j], k2[i])."""

    controller: str
    delta: float
    k3: float
    k1: np.ndarray
    k2: np.ndarray
    families: tuple
    verdicts: List[List[str]]
    verdict_family: List[List[Optional[str]]]
    use_proof: bool
    refute: bool
    seconds: float = 0.0
    paper_points: List[dict] = field(default_factory=list)
    blocks: Optional[dict] = None      # counts of the block pass (None: every point one by one)

    def counts(self) -> dict:
        flat = [(v, f) for row, frow in zip(self.verdicts, self.verdict_family) for v, f in zip(row, frow)]
        out = {}
        for v, f in flat:
            key = v if f is None else f"{v} ({f})"
            out[key] = out.get(key, 0) + 1
        return out

    def to_json(self) -> dict:
        return {"controller": self.controller, "delta": self.delta, "k3": self.k3, "k1": self.k1.tolist(),
                "k2": self.k2.tolist(), "families": list(self.families), "verdicts": self.verdicts,
                "verdict_family": self.verdict_family, "proof": self.use_proof, "refute": self.refute,
                "counts": self.counts(), "paper_points": self.paper_points, "seconds": self.seconds,
                "blocks": self.blocks}


def paper_points(controller: str, delta: float, k3_map: float) -> List[dict]:
    """The paper's Table 1 joints mapped into the plane (see the module docstring)."""
    from ..paper import paper_gainset

    gs = paper_gainset(controller)
    pts = []
    for j in range(gs.n_joints):
        g = gs.joint(j)
        L = k3_map / g["k3"]              # scale the paper set so that its k3 equals the map's
        s = scaling.scale_gains(controller, g, L)
        pts.append({"joint": j + 1, "k1": s["k1"], "k2": s["k2"], "delta_equivalent": delta / L,
                    "paper_gains": g})
    return pts


def region_map(controller: str, delta: float, k3: float, k1_range: Sequence[float], k2_range: Sequence[float],
               n1: int = 40, n2: int = 40, families: Sequence[str] = ("paper", "gf4", "gf6"),
               use_proof: bool = True, refute: bool = False, executor=None, progress=None,
               blocks: Optional[bool] = None) -> RegionMap:
    """Verdicts on a log-spaced n1 x n2 grid of (k1, k2) at fixed k3 and Delta.

    ``blocks`` (default: on when ``use_proof``): certificates proven at a block's corners prove the
    block (:mod:`.region_blocks`); off, every point runs the per-point procedure.
    """
    t0 = time.perf_counter()
    k1 = np.geomspace(k1_range[0], k1_range[1], n1)
    k2 = np.geomspace(k2_range[0], k2_range[1], n2)
    pts = paper_points(controller, delta, k3)
    blocks = use_proof if blocks is None else (blocks and use_proof)
    # the paper's points are verified themselves (exactly where they sit), not read off the grid
    extra = [(controller, p["k1"], p["k2"], float(k3), float(delta), tuple(families), use_proof, refute) for p in pts]
    stats = None
    if blocks:
        from .region_blocks import block_map

        bm = block_map(controller, k1, k2, k3, delta, families, use_proof, refute, executor,
                       progress and (lambda done, total: progress(done, n1 * n2 + len(pts))))
        grid = [bm.results[(i, j)] for i in range(n2) for j in range(n1)]
        res = grid + run_jobs(map_job, extra, executor)
        stats = {"points_proven_by_blocks": bm.n_block_points, "block_proof_jobs": bm.n_cross,
                 "blocks_proven_by_a_common_certificate": bm.n_common,
                 "points_run_one_by_one": n1 * n2 - bm.n_block_points,
                 "of_which_proven_by_a_neighbours_certificate": bm.n_hinted}
    else:
        jobs = [(controller, float(a), float(b), float(k3), float(delta), tuple(families), use_proof, refute)
                for b in k2 for a in k1]
        res = run_jobs(map_job, jobs + extra, executor, progress)
    verdicts = [[res[i * n1 + j]["verdict"] for j in range(n1)] for i in range(n2)]
    fams = [[res[i * n1 + j]["family"] for j in range(n1)] for i in range(n2)]
    for p, r in zip(pts, res[n1 * n2:]):
        p["verdict"], p["family"] = r["verdict"], r["family"]
    return RegionMap(controller, float(delta), float(k3), k1, k2, tuple(families), verdicts, fams, use_proof,
                     refute, time.perf_counter() - t0, pts, stats)


def plot_map(rmap: RegionMap, path) -> None:
    """PNG: one colour per (verdict level, family), paper points marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    keys = [("proven", f) for f in rmap.families] + [("numerically verified", f) for f in rmap.families] + \
        [("not certified", None), ("refuted", None)]
    greens = plt.cm.Greens(np.linspace(0.85, 0.45, len(rmap.families)))
    blues = plt.cm.Blues(np.linspace(0.7, 0.35, len(rmap.families)))
    colours = list(greens) + list(blues) + [(0.92, 0.92, 0.92, 1.0), (0.85, 0.3, 0.3, 1.0)]
    index = {k: i for i, k in enumerate(keys)}
    grid = np.array([[index[(v, f if v in ("proven", "numerically verified") else None)]
                      for v, f in zip(row, frow)] for row, frow in zip(rmap.verdicts, rmap.verdict_family)])
    fig, ax = plt.subplots(figsize=(7.5, 6))
    e1, e2 = np.log(rmap.k1), np.log(rmap.k2)
    edges1 = np.exp(np.r_[e1[0] - (e1[1] - e1[0]) / 2, (e1[1:] + e1[:-1]) / 2, e1[-1] + (e1[-1] - e1[-2]) / 2])
    edges2 = np.exp(np.r_[e2[0] - (e2[1] - e2[0]) / 2, (e2[1:] + e2[:-1]) / 2, e2[-1] + (e2[-1] - e2[-2]) / 2])
    ax.pcolormesh(edges1, edges2, grid, cmap=ListedColormap(colours), vmin=-0.5, vmax=len(colours) - 0.5)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for p in rmap.paper_points:
        ax.plot(p["k1"], p["k2"], "k*", ms=11)
        tag = p.get("verdict", "")
        ax.annotate(f"J{p['joint']} (Δ={p['delta_equivalent']:.3g}: {tag})", (p["k1"], p["k2"]), textcoords="offset points",
                    xytext=(5, 5), fontsize=8)
    ax.set_xlabel("k1")
    ax.set_ylabel("k2")
    ax.set_xlim(edges1[0], edges1[-1])
    ax.set_ylim(edges2[0], edges2[-1])
    name = {"dic": "DIC", "3sta": "3-STA"}[rmap.controller]
    ax.set_title(f"{name}: certified region, k3 = {rmap.k3:g}, Δ = {rmap.delta:g}\n"
                 f"(stars: paper Table 1 joints scaled to this k3; label = the Δ they correspond to and their own verdict)", fontsize=9)
    present = {(v, f if v in ("proven", "numerically verified") else None)
               for row, frow in zip(rmap.verdicts, rmap.verdict_family) for v, f in zip(row, frow)}
    handles = [Patch(color=colours[index[k]], label=k[0] if k[1] is None else f"{k[0]} ({k[1]})")
               for k in keys if k in present]
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    tmp = f"{path}.tmp.png"
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    import os

    os.replace(tmp, path)
