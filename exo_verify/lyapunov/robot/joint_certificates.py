"""The joint certificates of a robot-level verdict: capacities, search, small-gain needs, proofs.

:func:`joint_certificates` takes the model bounds along the desired trajectory, sets the
capacities every joint proof must cover (the b range, D_j = rest_j + sum_i beta_ji k3_i with a
margin, the coupling bounds with a margin), searches each joint's certificate for the robot-level
objective (on the process pool), estimates the capacities on samples, asks the small-gain
condition how much of them it needs, and proves each joint at a pair backed off towards that
need (docs/robot_level.md, sections 2-4).  Nothing here is trusted before its proof.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ...defaults import ROBOT_FAMILY_ORDER
from ...parallel import run_jobs
from .joint_proof import prove_joint
from .joint_search import capacity_pair, search_joint
from .small_gain import small_gain

#: D_j capacities tried, as multiples of the bound along the trajectory (largest first)
DELTA_MARGINS = (2.0, 1.3, 1.05)
#: k3_j b-_j / D_j of the gain-limited capacity, tried first where it exceeds the largest margin
#: (gains far above the trajectory's bound: the region may then grow until delta reaches it)
GAIN_CAP_RATIO = 2.1
#: widening of the b range and of the coupling bounds beyond their values along the trajectory
B_MARGIN, BETA_MARGIN = 0.25, 0.25
#: the families --family auto tries, in order (exo_verify.defaults.ROBOT_FAMILY_ORDER)
FAMILIES_AUTO = ROBOT_FAMILY_ORDER
#: the order auto tried before gf7 and gf8 joined it (a certificate that records it is read as such)
FAMILIES_AUTO_BEFORE = ("gf6", "gf5", "gf4")
#: the joint proofs' rate target: a share of the sampled rate, then none (:func:`.joint_proof.rate_targets`)
RATE_TARGET = "auto"


def delta_bound(mb, k3) -> np.ndarray:
    """D_j = rest_j + sum_{i != j} beta_ji k3_i (rigorous upper bounds, rounded up; inf if not finite)."""
    out = []
    for j in range(len(k3)):
        row = [float(mb.delta_rest[j])] + [float(mb.coupling[j][i]) for i in range(len(k3)) if i != j]
        if not all(np.isfinite(row)):
            out.append(np.inf)
            continue
        total = Fraction(float(mb.delta_rest[j])) + sum((Fraction(float(mb.coupling[j][i])) * Fraction(float(k3[i]))
                                                       for i in range(len(k3)) if i != j), Fraction(0))
        f = float(total)
        out.append(f if Fraction(f) >= total else float(np.nextafter(f, np.inf)))
    return np.array(out)


def _caps(mb0, k3, factor, scale):
    lo, hi = np.asarray(mb0.b_lo, float), np.asarray(mb0.b_hi, float)
    width = hi - lo
    b_cap = (lo - B_MARGIN * width, hi + B_MARGIN * width)
    beta = np.asarray(mb0.coupling, float)
    beta_cap = np.zeros_like(beta) if scale == 0 else beta * (1 + BETA_MARGIN) + 1e-12 * (beta > 0)
    return b_cap, beta_cap, delta_bound(mb0, k3) * factor


def _search_one(controller, g, delta_cap, b_range, family, coupled):
    """(JointSearch, sampled capacity pair or None)."""
    js = search_joint(controller, g, delta_cap, b_range, family, coupled)
    if not js.found or not coupled:
        return js, None
    return js, capacity_pair(controller, g, delta_cap, b_range, js.terms, js.coefficients, js.section)


def _prove_one(controller, g, js, delta_cap, b_range, pair, needed: float, budget, velocity_ratios: bool):
    """(JointProof, proven pair): the proof at the sampled pair backed off towards the share of the
    capacity the small-gain condition needs (``needed``, a fraction of the sampled Gamma); with
    ``velocity_ratios`` (``--velocity-terms e2``) the proof records its box-wise velocity ratios."""
    if pair is None:
        res = prove_joint(controller, g, js.terms, js.coefficients, b_range, delta_cap, 0, 0, budget, js.section,
                          RATE_TARGET, velocity_ratios)
        return res, (Fraction(0), Fraction(0))
    m = int(js.terms[0].degree)
    res = None
    for target in (min(0.5, 3 * needed), min(0.5, 1.2 * needed)):
        share = max(target, needed * 1.01) ** (1.0 / (m - 1))       # alpha and eta backed off alike
        alpha, eta = Fraction(pair[0] * share), Fraction(pair[1] * share)
        res = prove_joint(controller, g, js.terms, js.coefficients, b_range, delta_cap, alpha, eta, budget,
                          js.section, RATE_TARGET, velocity_ratios)
        if res.proven:
            return res, (alpha, eta)
    return res, None


def scalings(sg, pairs, m):
    """s_j = (alpha^_j / alpha_j)^(m-2) (alpha_j = 0: s_j from eta alone, or 1)."""
    out = []
    for (a_hat, e_hat), a, e in zip(pairs, sg.alpha, sg.eta):
        if a > 0:
            out.append((Fraction(a_hat) / a) ** (m - 2))
        elif e > 0 and e_hat > 0:
            out.append(e / Fraction(e_hat))
        else:
            out.append(Fraction(1))
    return out


def joint_certificates(rep, model, gainset, mb0, families, coupled, budget, say):
    """Caps, proofs, pairs, family and degree for the first margin and family that prove every joint."""
    n = gainset.n_joints
    k3 = np.asarray(gainset.gains["k3"], float)
    last = None
    attempts = _attempts(mb0, k3, rep.uncertainty_scale)
    for k, (label, caps) in enumerate(attempts):
        short = [j for j in range(n) if k3[j] * caps[0][0][j] <= caps[2][j]]
        if short and k == len(attempts) - 1:
            _k3_short(rep, short, k3, caps, mb0)
            return None
        if short:
            continue
        for fam in families:
            say(f"scale {rep.uncertainty_scale:g}: joint certificates ({fam}, D = {label})")
            found = _family_certificates(rep, gainset, caps, fam, coupled, budget)
            if isinstance(found, str):
                last = found
                continue
            return (caps, *found, fam, int(found[0][0].degree))
    rep.reason = f"no family proved every joint at the capacities tried (last: {last})"
    return None


def _attempts(mb0, k3, scale) -> list:
    """(label, caps) in the order tried: where the gains allow more than the largest margin, the
    gain-limited capacity D_j = max(k3_j b-_j / GAIN_CAP_RATIO, DELTA_MARGINS[0] x the trajectory
    bound) first, then the margins.  Any D_j at least the trajectory bound is valid: the fixed point
    of the region checks the bounds against the D_j the proofs were made for."""
    out = [(f"{f:g} x the trajectory bound", _caps(mb0, k3, f, scale)) for f in DELTA_MARGINS]
    b_cap, beta_cap, widest = out[0][1]
    gain = np.asarray(k3, float) * b_cap[0] / GAIN_CAP_RATIO
    if np.all(np.isfinite(widest)) and np.any(gain > widest):
        out.insert(0, (f"max(k3 b- / {GAIN_CAP_RATIO:g}, {DELTA_MARGINS[0]:g} x the trajectory bound)",
                       (b_cap, beta_cap, np.maximum(gain, widest))))
    return out


def _k3_short(rep, short, k3, caps, mb0) -> None:
    b_lo, beta = caps[0][0], np.asarray(mb0.coupling, float)
    rho = float(np.max(np.abs(np.linalg.eigvals(beta / b_lo[:, None])))) if len(b_lo) else 0.0
    for j in short:
        rep.joints[j].failing = (f"k3 b- = {k3[j] * b_lo[j]:.4g} <= D = {caps[2][j]:.4g} (ratio "
                                 f"{caps[2][j] / (k3[j] * b_lo[j]):.3g}): k3 cannot dominate the perturbation bound")
    rep.reason = (f"k3 does not dominate the proven perturbation bound on joint(s) "
                  f"{', '.join(str(j + 1) for j in short)}"
                  + (f"; the k3 terms the coupling puts into delta can be dominated by some k3 only if the spectral "
                     f"radius of |B_ji| / b-_j is < 1, and it is {rho:.3g}" if rho > 0 else ""))


def _family_certificates(rep, gainset, caps, fam, coupled, budget):
    """(proofs, pairs) for one family, or a string saying what failed."""
    n, controller = gainset.n_joints, gainset.controller
    b_cap, beta_cap, delta_cap = caps
    for j, jr in enumerate(rep.joints):
        jr.family, jr.b_range, jr.delta_cap = fam, (float(b_cap[0][j]), float(b_cap[1][j])), float(delta_cap[j])
    jobs = [(controller, gainset.joint(j), float(delta_cap[j]), rep.joints[j].b_range, fam, coupled) for j in range(n)]
    searches = run_jobs(_search_one, jobs)
    for j, (js, pair) in enumerate(searches):
        if not js.found or (coupled and pair is None):
            rep.joints[j].failing = f"no certificate ({js.reason or 'no positive capacity on samples'})"
            return f"joint {j + 1}, family {fam}: {rep.joints[j].failing}"
    m = int(searches[0][0].terms[0].degree)
    needed = [0.0] * n
    if coupled:
        est = small_gain(beta_cap, [p[2] for _, p in searches], m)
        if not est.holds:
            for j, r in enumerate(est.ratios):
                rep.joints[j].small_gain_ratio = r
            rep.reason = f"small-gain condition fails already on the sampled capacities: {est.reason}"
            return f"family {fam}: {rep.reason}"
        needed = est.ratios
    proofs, pairs = [], []
    jobs = [(controller, gainset.joint(j), js, float(delta_cap[j]), rep.joints[j].b_range, pair, needed[j], budget,
             rep.velocity_in_e2)
            for j, (js, pair) in enumerate(searches)]
    for j, ((js, _pair), (res, proven_pair)) in enumerate(zip(searches, run_jobs(_prove_one, jobs))):
        jr = rep.joints[j]
        if res is None or not res.proven or proven_pair is None:
            jr.failing = f"joint proof: {res.reason if res is not None else 'not run'}"
            return f"joint {j + 1}, family {fam}: {jr.failing}"
        jr.proof, jr.terms, jr.coefficients, jr.failing = res, js.terms, js.coefficients, ""
        jr.capacity = proven_pair[0] ** (m - 2) * proven_pair[1] if coupled else None
        proofs.append(res)
        pairs.append(proven_pair)
    return proofs, pairs
