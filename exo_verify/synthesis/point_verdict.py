"""The verdict of one gain point: the procedure every point of a certified-region map and every
candidate of a gain synthesis goes through (:func:`map_job`).

Family by family, in the order given: the neighbours' refuting states first (a family whose LP has
no positive margin on them cannot certify the point), then the neighbours' certificates (a proof of
any certificate here proves the point), then the family's own fast search (in stages, its LP
warm-started, its refinement batched: :data:`FAST_SEARCH`) sent straight to the interval proof
(:data:`MAP_PROOF_SPLIT`), and, for what that leaves open, :func:`exo_verify.lyapunov.verify_joint`
on that family alone.  So a point is proven whenever ``verify_joint`` with ``--family auto`` proves
it, and possibly more often (docs/map.md).

The strategy (:class:`PointStrategy`, by name from :data:`POINT_STRATEGIES`) is passed explicitly
through every job: "staged" (the default) as above, "unstaged" the default search, split rule and
``verify_joint`` per candidate (the benchmarks' baseline).  ``EXO_VERIFY_UNSTAGED_MAP=1`` only sets
the default name (``defaults.strategy_default``), read where a map or a synthesis starts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

from ..defaults import PROOF_SPLIT, choose

#: a neighbour's certificate tried at a grid point may examine at most this many times the boxes its
#: own proof needed (a budget in work, so the verdicts do not depend on the machine)
CROSS_PROOF_FACTOR = 4

#: options of the map's first search at a point (:func:`exo_verify.lyapunov.search.search`): in
#: stages (the first stage on a grid of 18 steps, the fine grid of 36 from the switch to the
#: refinement on), its LP re-solved from the last round's basis (HiGHS), its worst states refined
#: by the batched stencil instead of IPOPT (strategy "staged")
FAST_SEARCH = {"staged": True, "lp": "highs", "refine": "stencil", "stage_grid_n": 18}

#: the split rule of the map's interval proofs (:func:`exo_verify.lyapunov.proof.prove`): halve a box
#: along the side where V and V-dot vary most (2-5x fewer boxes at the region's edge than the widest
#: side, the default of ``exo-verify``; strategy "staged")
MAP_PROOF_SPLIT = "smear"


@dataclass(frozen=True)
class PointStrategy:
    """How the verdict of a map point or a synthesis candidate is reached.

    Attributes
    ----------
    name : str, its key in :data:`POINT_STRATEGIES`
    search : tuple of (option, value), the options of the point's first search
        (:func:`exo_verify.lyapunov.search.search`)
    split : str, the split rule of its interval proofs
    certifier : str, "map" (a synthesis candidate goes through :func:`map_job`) or "verify_joint"
    """

    name: str
    search: tuple
    split: str
    certifier: str

    def search_options(self) -> dict:
        return dict(self.search)


#: the strategies by name (the default: ``defaults.POINT_STRATEGY``)
POINT_STRATEGIES = {
    "staged": PointStrategy("staged", tuple(FAST_SEARCH.items()), MAP_PROOF_SPLIT, "map"),
    "unstaged": PointStrategy("unstaged", (), PROOF_SPLIT, "verify_joint"),
}


def point_strategy(name: Optional[str] = None) -> PointStrategy:
    """The :class:`PointStrategy` named ``name`` (None: the default, ``defaults.strategy_default``);
    an unknown name raises InputError naming the choices."""
    return choose("point_strategy", POINT_STRATEGIES, name, "point strategy")


def strategy_name(name: Optional[str] = None) -> str:
    """The name of the strategy a map or a synthesis passes to its jobs: ``name``, else the default."""
    return point_strategy(name).name


def _fast_proof(controller: str, gains: dict, delta: float, family: str, keep_states: bool = False,
                strategy: PointStrategy = POINT_STRATEGIES["staged"]):
    """The family's search (in stages, its LP warm-started, its refinement batched:
    ``strategy.search``), its coefficients rounded to exact ones, then straight to the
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
    from ..lyapunov import (
        exact_coefficients,
        infeasible_states,
        necessary_condition,
        prove_certificate,
        search_coefficients,
    )

    if not necessary_condition(gains, delta)[0]:
        return "open", None
    fam_n, res = search_coefficients(controller, family, gains, delta, **strategy.search_options())
    if res.lp_infeasible:
        return "infeasible", infeasible_states(controller, gains, delta, fam_n, res) if keep_states else None
    if not res.feasible:                # e.g. not converged within its rounds: verify_joint decides
        return "open", None
    coeffs, _, sign_ok = exact_coefficients(controller, family, fam_n.terms, gains, delta, fam_n, res.w)
    if not sign_ok:
        return "open", None
    proof, _ = prove_certificate(controller, gains, delta, fam_n.terms, coeffs, split=strategy.split,
                                 record=False)
    if proof is not None and proof.proven:
        return "proven", (list(fam_n.terms), list(coeffs), proof.n_boxes)
    return "open", None


def _proven(family, terms, coeffs, boxes) -> dict:
    return {"verdict": "proven", "family": family, "terms": terms, "coefficients": coeffs, "boxes": boxes}


def prove_neighbour(controller: str, family: str, gains: dict, delta: float, terms, coeffs,
                    boxes: int, strategy: Optional[str] = None) -> Optional[int]:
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
    proof, _ = prove_certificate(controller, gains, delta, terms, coeffs, budget, split=point_strategy(strategy).split,
                                 record=False)
    return proof.n_boxes if proof is not None and proof.proven else None


def _hinted_proof(controller: str, family: str, gains: dict, delta: float, hints: Sequence,
                  strategy: Optional[str] = None) -> Optional[tuple]:
    """The first of the neighbours' certificates (terms, coefficients, boxes) proven at ``gains``."""
    for terms, coeffs, boxes in hints:
        n = prove_neighbour(controller, family, gains, delta, terms, coeffs, boxes, strategy)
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
            refuters: Optional[dict] = None, keep_states: bool = False, strategy: Optional[str] = None) -> dict:
    """Verdict of one grid point (a picklable job): ``verdict``, ``family`` and, when proven, the
    certificate (``terms``, ``coefficients``, ``boxes`` of its proof); ``infeasible_on``: family ->
    the few states (normalised coordinates) on which that family was found to have no certificate.

    ``hints``: family -> neighbours' certificates of that family; when the family's turn comes they
    are proven here first (a proof of any certificate at this point is a proof of the point), and
    the family's search runs only when none holds.  ``refuters``: family -> neighbours' states of
    ``infeasible_on``; when the family's LP at this point has no positive margin on them either, the
    family cannot certify this point (the same test as its search's first LP) and is skipped.
    ``keep_states``: also find ``infeasible_on`` where this point's own search fails (a few ms of
    LP each; the map by blocks passes them on to the next points).  ``strategy``: the name of the
    :class:`PointStrategy` (None: the default).
    """
    from ..lyapunov import verify_joint

    st = point_strategy(strategy)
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
        hinted = (_hinted_proof(controller, fam, gains, delta, (hints or {}).get(fam, ()), st.name) if use_proof
                  else None)
        if hinted is not None:
            return dict(_proven(fam, *hinted), hinted=True, infeasible_on=_known(dead))
        fast, detail = _fast_proof(controller, gains, delta, fam, keep_states, st) if use_proof else ("open", None)
        if fast == "proven":
            return dict(_proven(fam, *detail), infeasible_on=_known(dead))
        if fast == "infeasible" and skip_ok:
            dead[fam] = None if detail is None else detail.tolist()
            continue
        rep = verify_joint(controller, gains, delta, 1, fam, use_proof=use_proof,
                           bisect=False, paper=False, refute_sim=False, split=st.split)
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
