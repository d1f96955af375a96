"""The robot-level verdict: every premise proven true of the robot, its uncertainty and its coupling.

:func:`verify_robot` runs, for one uncertainty scale (docs/robot_level.md):

1. model bounds along the desired trajectory (zero errors): b, |B_ji|, the rest of delta;
2. capacities with margins: the b range, D_j = rest_j + sum_i beta_ji k3_i times a margin, beta
   times a margin (scale 0: beta = 0 exactly, no coupling);
3. per joint, a certificate searched for the robot-level objective and its interval proof at the
   capacities (:mod:`.joint_search`, :mod:`.joint_proof`); the proven pair gives the capacity Gamma_j;
4. the small-gain condition with the capped beta (:mod:`.small_gain`, exact check): weights lambda_j
   and scalings s_j of the certificates;
5. the largest level c of W = sum lambda_j s_j V_j whose region the model bounds keep inside the
   capacities (:mod:`.region`): invariance;
6. the region of attraction in physical units and the settling-time bound T = m c^(1/m) / kappa.

When something fails the verdict is "not certified" with the condition and its ratio; "refuted"
needs a diverging closed-loop simulation of the robot (:mod:`.witness`).
"""

from __future__ import annotations

import time
from fractions import Fraction
from typing import Callable, Optional

import numpy as np

from ...errors import InputError
from ..proof import ProofBudget
from .claims import rate_and_settling_time, region_of_attraction
from .joint_certificates import FAMILIES_AUTO, delta_bound, joint_certificates, scalings
from .region import box_from_rho, largest_level, rho_of_level, root_upper
from .report import RobotJoint, RobotReport, region_json
from .small_gain import small_gain
from .velocity_terms import SHARE_MAX, adjusted_rates, velocity_shares

#: section norm of the smallest level tried by the fixed point
SMALL_RHO = 1e-6


def _zero_region(n):
    from .model_bounds import ModelRegion as Region

    z = np.zeros(n)
    return Region(z, z, z, z)


def _bounds(model, scenario, region, scale, compensation, disturbance=True, velocity_in_e2=False):
    from .model_bounds import model_bounds

    return model_bounds(model, scenario, region, uncertainty_scale=scale, compensation=compensation,
                        disturbance=disturbance, velocity_in_e2=velocity_in_e2)


class RegionCheck:
    """check(c): do the model bounds on the region of W <= c stay within the capacities?

    ``velocity``: None (the velocity terms differentiated into delta), or per joint the box-wise
    ratios (psi, psiD, psiY) of its proof: the velocity terms stay in the e2 equation and each joint's
    share r_j of :mod:`.velocity_terms` must be at most ``SHARE_MAX``; ``shares`` holds those of the
    last level that closed."""

    def __init__(self, model, scenario, scale, compensation, gset, sections, lam_s, v_min, m, caps, disturbance=True,
                 velocity=None):
        self.args = (model, scenario, scale, compensation, disturbance)
        self.gset, self.sections, self.lam_s, self.v_min, self.m = gset, sections, lam_s, v_min, m
        self.b_cap, self.beta_cap, self.delta_cap = caps
        self.velocity = velocity
        self.last_ok, self.last_fail, self.shares = None, None, None

    def __call__(self, c) -> bool:
        from .model_bounds import ModelRegion as Region

        model, scenario, scale, comp, dist = self.args
        rho = rho_of_level(c, self.lam_s, self.v_min, self.m)
        box = box_from_rho(self.gset.controller, [self.gset.joint(j) for j in range(self.gset.n_joints)],
                           self.sections, rho)
        mb = _bounds(model, scenario, Region(box.e1_max, box.e2_max, box.e3_max, box.u0_max), scale, comp, dist,
                     self.velocity is not None)
        D = delta_bound(mb, self.gset.gains["k3"])
        problems = []
        shares = self._shares(mb, rho, problems) if self.velocity is not None else None
        for j in range(len(D)):
            if not (self.b_cap[0][j] <= mb.b_lo[j] and mb.b_hi[j] <= self.b_cap[1][j]):
                problems.append(f"joint {j + 1}: b in [{mb.b_lo[j]:.4g}, {mb.b_hi[j]:.4g}] leaves the proven "
                                f"[{self.b_cap[0][j]:.4g}, {self.b_cap[1][j]:.4g}]")
            if not D[j] <= self.delta_cap[j]:
                problems.append(f"joint {j + 1}: |delta| bound {D[j]:.4g} > the proven {self.delta_cap[j]:.4g} "
                                f"(ratio {D[j] / self.delta_cap[j]:.3g})")
        if not mb.established:
            problems.append("the model bounds could not be established on this region (a matrix inverse failed)")
        over = ~(np.asarray(mb.coupling, float) <= self.beta_cap)
        if np.any(over):
            j, i = np.argwhere(over)[0]
            problems.append(f"|B_{j + 1}{i + 1}| bound {mb.coupling[j][i]:.3g} > the small-gain's "
                            f"{self.beta_cap[j, i]:.3g}")
        record = (c, box, mb, D, problems)
        if problems:
            self.last_fail = record
            return False
        self.last_ok, self.shares = record, shares
        return True

    def _shares(self, mb, rho, problems):
        """The shares r_j of the velocity terms (exact), appending a problem where one exceeds SHARE_MAX."""
        ratios = self.velocity
        g = np.asarray(mb.velocity, float)
        if not (np.all(np.isfinite(g)) and np.all(np.isfinite(np.asarray(ratios, float)))):
            problems.append("the velocity terms of the e2 equation could not be bounded on this region")
            return None
        shares = velocity_shares(self.lam_s, ratios, rho, g, self.m)
        for j, r in enumerate(shares):
            if r > SHARE_MAX:
                problems.append(f"joint {j + 1}: the velocity terms of the e2 equation take {float(r):.3g} of the "
                                f"decrease margin (at most {float(SHARE_MAX):g})")
        return shares


def verify_robot(model, gainset, scenario="tracking", uncertainty_scale: float = 1.0, compensation: bool = False,
                 family: str = "auto", budget: ProofBudget = ProofBudget(),
                 say: Optional[Callable[[str], None]] = None, witness: bool = True,
                 disturbance: bool = True, velocity_in_e2: bool = False) -> RobotReport:
    """The robot-level verdict of ``gainset`` (3-STA or DIC) on ``model`` for one uncertainty scale;
    ``velocity_in_e2``: keep the velocity terms in the e2 equation (docs/robot_level.md, section 9)."""
    say = say or (lambda msg: None)
    t0 = time.perf_counter()
    controller, n = gainset.controller, gainset.n_joints
    if controller not in ("dic", "3sta"):
        raise InputError(f"controller '{controller}': the robot-level verdict needs 3-STA or DIC gains")
    if n != model.n:
        raise InputError(f"{gainset.source}: {n} joints in the gains file, but the robot '{model.robot.name}' "
                         f"has {model.n}")
    sc = _scenario(scenario, model)
    joints = [RobotJoint(j + 1) for j in range(n)]
    rep = RobotReport(controller, sc.name, float(uncertainty_scale), bool(compensation), "not certified", "", joints)
    rep.disturbance = bool(disturbance)
    rep.velocity_in_e2 = bool(velocity_in_e2)
    families = FAMILIES_AUTO if family == "auto" else (family,)
    rep.families = (family, tuple(families))
    say(f"scale {uncertainty_scale:g}: model bounds along the desired trajectory")
    tb = time.perf_counter()
    mb0 = _bounds(model, sc, _zero_region(n), uncertainty_scale, compensation, disturbance, velocity_in_e2)
    rep.seconds["bounds"] = time.perf_counter() - tb
    coupled = uncertainty_scale != 0 and float(np.max(np.asarray(mb0.coupling, float))) > 0
    tp = time.perf_counter()
    found = joint_certificates(rep, model, gainset, mb0, families, coupled, budget, say)
    rep.seconds["proofs"] = time.perf_counter() - tp
    if found is None:
        return _finish(rep, gainset, model, sc, witness, t0, say)
    caps, proofs, pairs, fam, m = found
    sg = small_gain(caps[1], [Fraction(a) ** (m - 2) * Fraction(e) if coupled else Fraction(1) for a, e in pairs], m) \
        if coupled else small_gain(np.zeros((n, n)), [Fraction(1)] * n, m)
    for j, jr in enumerate(joints):
        jr.small_gain_ratio = sg.ratios[j] if sg.ratios else None
    if not sg.holds:
        rep.reason = f"small-gain condition {sg.reason}"
        for j, jr in enumerate(joints):
            if sg.ratios and sg.ratios[j] > 1:
                jr.failing = f"small gain: alpha^(m-2) eta is {sg.ratios[j]:.3g} x the proven capacity"
        return _finish(rep, gainset, model, sc, witness, t0, say)
    s = scalings(sg, pairs, m) if coupled else [Fraction(1)] * n
    lam_s = [sg.lam[j] * s[j] for j in range(n)]
    for j, jr in enumerate(joints):
        jr.alpha, jr.eta, jr.scale = sg.alpha[j], sg.eta[j], s[j]
    rep.lam, rep.small_gain_eps, rep.beta_cap = sg.lam, sg.eps, caps[1]
    tf = time.perf_counter()
    say(f"scale {uncertainty_scale:g}: fixed point of the region and the bounds")
    # W = sum (lambda_j s_j) V_j: lam_s carries the scalings, so the unscaled v_min of V_j goes here
    check = RegionCheck(model, sc, uncertainty_scale, compensation, gainset, [p.section for p in proofs], lam_s,
                        [p.v_min for p in proofs], m, caps, disturbance, velocity_premise(proofs, velocity_in_e2))
    c_ok, c_bad = fixed_point_level(check, lam_s, [p.v_min for p in proofs], m)
    rep.seconds["fixed_point"] = time.perf_counter() - tf
    rep.level, rep.level_refused = c_ok, c_bad
    if c_ok is None:
        rep.reason = "the region does not close even for a tiny level: " + "; ".join(check.last_fail[4])
        return _finish(rep, gainset, model, sc, witness, t0, say)
    _proven(rep, check, proofs, lam_s, s, sg, m, c_ok, gainset)
    rep.seconds["total"] = time.perf_counter() - t0
    return rep


def fixed_point_level(check: RegionCheck, lam_s, v_min, m: int) -> tuple:
    """(largest level c found for which ``check`` holds, smallest found refused), by :func:`.region.largest_level`
    from the level whose section norms are at most SMALL_RHO (deterministic: ``exo-verify check`` re-derives it)."""
    c_small = min(float(ls) * vm for ls, vm in zip(lam_s, v_min)) * SMALL_RHO ** m
    return largest_level(check, c_small)


def velocity_premise(proofs, velocity_in_e2: bool):
    """The ``velocity`` argument of :class:`RegionCheck`: None, or the box-wise ratios of every proof."""
    if not velocity_in_e2:
        return None
    return [tuple(p.velocity_ratios) for p in proofs]


def _scenario(scenario, model):
    from ...simulate.scenarios import get_scenario

    return get_scenario(scenario, model.n) if isinstance(scenario, str) else scenario


def _proven(rep, check, proofs, lam_s, s, sg, m, c, gainset):
    c_val, box, mb, D, _ = check.last_ok
    rep.verdict = "proven"
    rep.degree = m
    for j, jr in enumerate(rep.joints):
        jr.verdict = "proven"
        jr.b_bounds = (float(mb.b_lo[j]), float(mb.b_hi[j]))
        jr.b_sampled = (float(mb.sampled_b_lo[j]), float(mb.sampled_b_hi[j]))
        jr.delta_bound = float(D[j])
        jr.delta_rest = float(mb.delta_rest[j])
        jr.delta_sampled = float(mb.sampled_delta_rest[j])
        jr.coupling = [float(v) for v in mb.coupling[j]]
        jr.coupling_sampled = [float(v) for v in mb.sampled_coupling[j]]
    rep.region = region_json(box)
    rep.initial_box = region_of_attraction(rep.controller, [gainset.joint(j) for j in range(gainset.n_joints)],
                                           [jr.terms for jr in rep.joints], [jr.coefficients for jr in rep.joints],
                                           [p.section for p in proofs], lam_s, c)
    rep.velocity_shares = None if check.shares is None else [float(r) for r in check.shares]
    rep.kappa, rep.settling_time_bound = rate_and_settling_time(
        adjusted_rates([p.kappa for p in proofs], check.shares), lam_s, m, c)
    rep.weights = [float(ls) for ls in lam_s]
    rep.reason = (f"W = sum lambda_j s_j V_j (degree {m}) decreases on the region W <= {c:.4g}, which the model "
                  f"bounds keep inside the proven capacities")
    rep.rests_on = ("interval proofs of each joint's condition at both b vertices (exact rational coefficients), "
                    "the exact rational small-gain check, and interval bounds of the robot model (rigorous sin/cos, "
                    "outward rounding) on the region; no sample enters the proof")


def _finish(rep, gainset, model, sc, witness, t0, say):
    if witness:
        from .witness import find_witness

        say(f"scale {rep.uncertainty_scale:g}: looking for a diverging closed-loop simulation (a witness)")
        w = find_witness(model, gainset, sc, rep.uncertainty_scale, rep.compensation, rep.disturbance)
        rep.witness = w
        if w.get("diverged"):
            rep.verdict = "refuted"
            rep.reason = f"closed-loop simulation diverges: {w['summary']}"
    rep.seconds["total"] = time.perf_counter() - t0
    return rep


def initial_errors_inside(rep: RobotReport, gainset, e1: float, e2: float) -> dict:
    """Does every initial error |e1_j| <= e1, |e2_j| <= e2 (e3_j = 0) lie in the proven region W <= c?

    Per joint the box is |x1| <= e1^(1/3), |x2| <= x2m^(1/2), x3 = 0 in the signed roots of V_j, with
    x2m = e2 (DIC) or e2 + k2 e1^(2/3) (3-STA, |psi| <= |e2| + k2 |e1|^(2/3)), radii rounded up; the
    interval bound of V_j on it (:func:`.joint_proof.v_upper_on_box`, the bound the region of attraction
    uses) gives sum_j lambda_j s_j V_j <= c in exact arithmetic when the box is inside.
    """
    from .joint_proof import v_upper_on_box

    if not rep.proven:
        return {"inside": False, "reason": "the rung is not proven"}
    total = Fraction(0)
    for j, jr in enumerate(rep.joints):
        g = gainset.joint(j)
        x2 = Fraction(e2) if rep.controller == "dic" else \
            Fraction(e2) + Fraction(g["k2"]) * Fraction(root_upper(Fraction(e1) ** 2, 3))
        radii = (root_upper(Fraction(e1), 3), root_upper(x2, 2), 0.0)
        v = v_upper_on_box(rep.controller, g, jr.terms, jr.coefficients, radii)
        total += Fraction(rep.lam[j]) * Fraction(jr.scale) * Fraction(v)
    ratio = float(total / Fraction(rep.level))
    inside = total <= Fraction(rep.level)
    return {"inside": bool(inside), "ratio": ratio,
            "reason": (f"W <= {float(total):.4g} on the box, inside the proven level {rep.level:.4g}" if inside else
                       f"refused: W reaches {float(total):.4g} on the box, {ratio:.3g} x the largest proven level "
                       f"{rep.level:.4g} (the region would have to be larger than the fixed point)")}
