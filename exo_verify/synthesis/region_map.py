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

import time
from dataclasses import dataclass, field
from typing import List, Optional, Sequence

import numpy as np

from ..files import replacing
from ..lyapunov import scaling
from ..parallel import run_jobs
from .point_verdict import (  # noqa: F401 (public here too)
    CROSS_PROOF_FACTOR,
    FAST_SEARCH,
    MAP_PROOF_SPLIT,
    POINT_STRATEGIES,
    map_job,
    point_strategy,
    prove_neighbour,
    strategy_name,
)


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
               blocks: Optional[bool] = None, strategy: Optional[str] = None) -> RegionMap:
    """Verdicts on a log-spaced n1 x n2 grid of (k1, k2) at fixed k3 and Delta.

    ``blocks`` (default: on when ``use_proof``): certificates proven at a block's corners prove the
    block (:mod:`.region_blocks`); off, every point runs the per-point procedure.  ``strategy``: the
    name of the point strategy (:data:`.point_verdict.POINT_STRATEGIES`; None: the default, resolved
    here and passed to every job).
    """
    t0 = time.perf_counter()
    strategy = strategy_name(strategy)
    k1 = np.geomspace(k1_range[0], k1_range[1], n1)
    k2 = np.geomspace(k2_range[0], k2_range[1], n2)
    pts = paper_points(controller, delta, k3)
    blocks = use_proof if blocks is None else (blocks and use_proof)
    # the paper's points are verified themselves (exactly where they sit), not read off the grid
    extra = [(controller, p["k1"], p["k2"], float(k3), float(delta), tuple(families), use_proof, refute, None, None,
              False, strategy) for p in pts]
    stats = None
    if blocks:
        from .region_blocks import block_map

        bm = block_map(controller, k1, k2, k3, delta, families, use_proof, refute, executor,
                       progress and (lambda done, total: progress(done, n1 * n2 + len(pts))), strategy)
        grid = [bm.results[(i, j)] for i in range(n2) for j in range(n1)]
        res = grid + run_jobs(map_job, extra, executor)
        stats = {"points_proven_by_blocks": bm.n_block_points, "block_proof_jobs": bm.n_cross,
                 "blocks_proven_by_a_common_certificate": bm.n_common,
                 "points_run_one_by_one": n1 * n2 - bm.n_block_points,
                 "of_which_proven_by_a_neighbours_certificate": bm.n_hinted}
    else:
        jobs = [(controller, float(a), float(b), float(k3), float(delta), tuple(families), use_proof, refute, None,
                 None, False, strategy) for b in k2 for a in k1]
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
        ax.annotate(f"J{p['joint']} (Δ={p['delta_equivalent']:.3g}: {tag})", (p["k1"], p["k2"]),
                    textcoords="offset points", xytext=(5, 5), fontsize=8)
    ax.set_xlabel("k1")
    ax.set_ylabel("k2")
    ax.set_xlim(edges1[0], edges1[-1])
    ax.set_ylim(edges2[0], edges2[-1])
    name = {"dic": "DIC", "3sta": "3-STA"}[rmap.controller]
    ax.set_title(f"{name}: certified region, k3 = {rmap.k3:g}, Δ = {rmap.delta:g}\n"
                 f"(stars: paper Table 1 joints scaled to this k3; label = the Δ they correspond to and their "
                 f"own verdict)", fontsize=9)
    present = {(v, f if v in ("proven", "numerically verified") else None)
               for row, frow in zip(rmap.verdicts, rmap.verdict_family) for v, f in zip(row, frow)}
    handles = [Patch(color=colours[index[k]], label=k[0] if k[1] is None else f"{k[0]} ({k[1]})")
               for k in keys if k in present]
    ax.legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    with replacing(path, suffix=".png") as tmp:   # the format follows the suffix
        fig.savefig(tmp, dpi=120)
    plt.close(fig)
