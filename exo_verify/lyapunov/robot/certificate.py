"""Robot certificates (format ``exo-verify-certificate/2``) and their checker.

A robot certificate holds every premise of a proven robot-level verdict and its claims
(docs/robot_level.md, section 7).  Premises: per joint the exact coefficients of V_j, the vertices
of b, the D and the pair (alpha^, eta^) its proof covers, and its scaling s_j; for the robot the
loop and the initial states (:mod:`.premises`: robot file, name and sha256, scenario, eq. 31 on or
off, compensation, uncertainty scale, the rule for L(0), the families), the degree m, the weights
lambda_j, the Young splits eps_ji and the coupling bounds beta_cap the small-gain check used.
Claims: the level c (``robot.level``), the region of attraction, the rate kappa of W and T
(``robot.recorded``) and the rate kappa_j of each joint (``joints[j].recorded.kappa``).

:func:`check_robot` trusts none of the recorded results: it redoes the exact small-gain check,
re-derives the region from the premises, re-proves every joint (:func:`.joint_proof.prove_joint`),
re-derives the model bounds on the box of W <= c under the recorded loop
(:func:`.model_bounds.model_bounds`) and the rates and T from the re-proven kappa_j, and compares
every claim with its re-derived value by the rule of :mod:`.claims`.  Format-1 files (per-joint
certificates) keep their own reader and checker.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...files import atomic_write
from ...validation import json_unique_keys
from ..certificate import fraction_str, parse_rational
from ..terms import COORDINATES, Term
from .claims import REGION_KEYS
from .premises import premises_json, read_premises

FORMAT2 = "exo-verify-certificate/2"


def _f(x) -> str:
    return fraction_str(Fraction(x))


def robot_certificate_json(rep, gainset, model, scenario) -> dict:
    """The JSON object of a robot certificate for a proven :class:`.report.RobotReport`."""
    coords = COORDINATES[rep.controller]
    joints = []
    for j, jr in enumerate(rep.joints):
        p = jr.proof
        joints.append({"joint": jr.joint, "controller": rep.controller, "gains": gainset.joint(j),
                       "family": jr.family, "coordinates": list(coords),
                       "terms": [t.to_json(coords) for t in jr.terms],
                       "coefficients": [_f(c) for c in jr.coefficients],
                       "b_range": [_f(b) for b in p.b_range], "delta": _f(p.delta),
                       "alpha": _f(p.alpha), "eta": _f(p.eta), "scale": _f(jr.scale),
                       "section": [float(v) for v in p.section], "rate_target": float(p.rate_target),
                       "recorded": {"v_min": p.v_min, "v_max": p.v_max, "phi_max": p.phi_max,
                                    "kappa": p.kappa, "n_boxes": p.n_boxes}})
    sg_eps = rep.small_gain_eps
    robot = {**premises_json(rep, model, scenario),
             **({"notes": list(model.robot.notes)} if model.robot.notes else {}),
             "degree": rep.degree, "level": rep.level,
             "lambda": [_f(v) for v in rep.lam], "eps": [[None if e is None else _f(e) for e in row] for row in sg_eps],
             "beta_cap": [[float(v) for v in row] for row in rep.beta_cap],
             "recorded": {"region": rep.initial_box, "kappa": rep.kappa,
                          "settling_time_bound": rep.settling_time_bound}}
    return {"format": FORMAT2, "joints": joints, "robot": robot}


def write_robot_certificate(path, rep, gainset, model, scenario) -> None:
    """Write the robot certificate atomically (temporary file, then rename)."""
    text = json.dumps(robot_certificate_json(rep, gainset, model, scenario), indent=1, allow_nan=False) + "\n"
    atomic_write(path, text, mode=0o644)


def _joint_entry(obj, i: int) -> dict:
    where = f"joints[{i}]"
    need = {"joint", "controller", "gains", "family", "terms", "coefficients", "b_range", "delta", "alpha", "eta",
            "scale", "section"}
    if not isinstance(obj, dict) or need - set(obj):
        raise InputError(f"{where}: missing field(s) {', '.join(sorted(need - set(obj or {})))}")
    controller = obj["controller"]
    if controller not in COORDINATES:
        raise InputError(f"{where}.controller: expected dic or 3sta, got {controller!r}")
    coords = COORDINATES[controller]
    g = obj["gains"]
    if not isinstance(g, dict) or set(g) != {"k1", "k2", "k3"} or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in g.values()):
        raise InputError(f"{where}.gains: expected positive k1, k2, k3")
    terms = [Term.from_json(t, coords, f"{where}.terms[{k}]") for k, t in enumerate(obj["terms"])]
    coeffs = [parse_rational(c, f"{where}.coefficients[{k}]") for k, c in enumerate(obj["coefficients"])]
    if len(terms) != len(coeffs) or not terms:
        raise InputError(f"{where}: {len(terms)} terms for {len(coeffs)} coefficients")
    b_range = [parse_rational(b, f"{where}.b_range") for b in obj["b_range"]]
    if len(b_range) != 2 or not 0 < b_range[0] <= b_range[1]:
        raise InputError(f"{where}.b_range: expected [b-, b+] with 0 < b- <= b+")
    vals = {k: parse_rational(obj[k], f"{where}.{k}") for k in ("delta", "alpha", "eta", "scale")}
    sec = obj["section"]
    if not (isinstance(sec, list) and len(sec) == 3 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                             and v > 0 for v in sec)):
        raise InputError(f"{where}.section: expected three positive numbers")
    if vals["delta"] <= 0 or vals["scale"] <= 0 or vals["alpha"] < 0 or vals["eta"] < 0:
        raise InputError(f"{where}: delta and scale must be positive, alpha and eta >= 0")
    # the proof's rate target (absent in files written before it existed: their proofs used none)
    target = _number(obj.get("rate_target", 0.0), f"{where}.rate_target", positive=False)
    rec = obj.get("recorded")
    if not isinstance(rec, dict) or "kappa" not in rec:
        raise InputError(f"{where}.recorded: missing claim field kappa (the rate of the joint)")
    return {"joint": obj["joint"], "controller": controller, "gains": {k: float(v) for k, v in g.items()},
            "family": obj["family"], "terms": terms, "coefficients": coeffs, "b_range": b_range,
            "section": tuple(float(v) for v in sec), "rate": _number(rec["kappa"], f"{where}.recorded.kappa"),
            "rate_target": target, **vals}


def _number(x, where: str, positive: bool = True) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or not (
            x > 0 if positive else x >= 0):
        raise InputError(f"{where}: expected a {'positive' if positive else 'non-negative'} finite number, got {x!r}")
    return float(x)


def _claims(robot: dict, n: int) -> dict:
    """The recorded claims of the robot block, validated (InputError naming the field)."""
    rec = robot.get("recorded")
    need = ("region", "kappa", "settling_time_bound")
    missing = [k for k in need if not isinstance(rec, dict) or k not in rec]
    if missing:
        raise InputError(f"robot.recorded: missing claim field(s) {', '.join(missing)}")
    region = rec["region"]
    if not isinstance(region, dict) or set(region) != set(REGION_KEYS) or not all(
            isinstance(region[k], list) and len(region[k]) == n for k in REGION_KEYS):
        raise InputError(f"robot.recorded.region: expected {', '.join(REGION_KEYS)} with one number per joint ({n})")
    return {"level": _number(robot["level"], "robot.level"),
            "region": {k: [_number(v, f"robot.recorded.region.{k}", False) for v in region[k]] for k in REGION_KEYS},
            "kappa": _number(rec["kappa"], "robot.recorded.kappa"),
            "settling_time_bound": _number(rec["settling_time_bound"], "robot.recorded.settling_time_bound")}


def load_format2(path):
    """The parsed object when ``path`` holds a format-2 certificate, else None (other formats are left
    to :func:`exo_verify.lyapunov.certificate.read_certificate`, which names any problem)."""
    try:
        obj = json.loads(Path(path).read_text(encoding="utf-8"), object_pairs_hook=json_unique_keys(str(path)))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError, InputError):  # named by read_certificate
        return None
    return obj if isinstance(obj, dict) and obj.get("format") == FORMAT2 else None


def read_robot_certificate(obj, path) -> tuple:
    """(joint entries, robot block) of a parsed format-2 object (InputError naming the field)."""
    try:
        joints = [_joint_entry(j, i) for i, j in enumerate(obj.get("joints") or [])]
        robot = obj["robot"]
        need = {"scenario", "uncertainty_scale", "compensation", "degree", "level", "lambda", "eps", "beta_cap"}
        if not isinstance(robot, dict) or need - set(robot):
            raise InputError(f"robot: missing field(s) {', '.join(sorted(need - set(robot or {})))}")
        n = len(joints)
        if n == 0 or len(robot["lambda"]) != n or len(robot["eps"]) != n or len(robot["beta_cap"]) != n:
            raise InputError(f"robot: lambda, eps and beta_cap need one entry per joint ({n})")
        m = robot["degree"]
        if isinstance(m, bool) or not isinstance(m, int) or m < 3:
            raise InputError(f"robot.degree: expected an integer >= 3, got {m!r}")
        for i, ent in enumerate(joints):
            if ent["joint"] != i + 1 or isinstance(ent["joint"], bool):   # entry i is the robot's joint i + 1
                raise InputError(f"joints[{i}].joint: expected {i + 1} (the joints in the robot's order), "
                                 f"got {ent['joint']!r}")
            if ent["controller"] != joints[0]["controller"]:
                raise InputError(f"joints[{i}].controller: {ent['controller']}, but joint 1 has "
                                 f"{joints[0]['controller']} (one controller for the robot)")
            if any(t.degree != m for t in ent["terms"]):
                raise InputError(f"joints[{i}].terms: not all of degree robot.degree = {m}")
        robot = dict(robot, lam=[parse_rational(v, "robot.lambda") for v in robot["lambda"]],
                     eps_exact=[[None if e is None else parse_rational(e, "robot.eps") for e in row]
                                for row in robot["eps"]],
                     premises=read_premises(robot, joints), claims=_claims(robot, n))
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"certificate {path}: malformed robot certificate ({exc})") from None
    except InputError as exc:
        raise InputError(f"certificate {path}: {exc}") from None
    return joints, robot


def check_robot(joints, robot, budget=None, say=None) -> dict:
    """Re-prove a robot certificate and re-derive its claims; {"proven": bool, "problems": [...],
    "joints": [...], "claims": [Comparison or a level entry, ...]} (the premises are those
    :func:`read_robot_certificate` validated; :func:`.premises.check_robot_files` is the caller's).
    ``say(message)``: optional, the stages as they start (a joint's re-proof, the model bounds)."""
    from ...gains import GainSet
    from ...simulate.scenarios import get_scenario
    from ...symbolic_model import build_model, load_robot
    from ..proof import ProofBudget
    from .claims import compare, rate_and_settling_time, region_of_attraction
    from .joint_proof import prove_joint
    from .small_gain import exact_constants
    from .velocity_terms import adjusted_rates
    from .verdict import RegionCheck, velocity_premise

    budget = budget or ProofBudget()
    say = say or (lambda message: None)
    m, problems, out, claims = int(robot["degree"]), [], [], []
    prem, rec = robot["premises"], robot["claims"]
    res = {"proven": False, "problems": problems, "joints": out, "claims": claims}
    say(f"{len(joints)} joint(s): the exact small-gain check and the region from the premises")
    # the exact small-gain check first: it is cheap, and it decides without any proof
    beta = [[Fraction(v) for v in row] for row in robot["beta_cap"]]
    alpha, eta = exact_constants(beta, robot["lam"], robot["eps_exact"], m)
    for j, ent in enumerate(joints):
        # s_j V_j carries (alpha^ s^(-1/(m-2)), s eta^): it covers (alpha_j, eta_j) iff both hold
        s = ent["scale"]
        if alpha[j] ** (m - 2) * s > ent["alpha"] ** (m - 2) or eta[j] > s * ent["eta"]:
            problems.append(f"joint {ent['joint']}: the small-gain constants (alpha {float(alpha[j]):.4g}, eta "
                            f"{float(eta[j]):.4g}) are not covered by the proven pair and scaling (exact check)")
    if problems:
        return res
    n, c = len(joints), rec["level"]
    lam_s = [robot["lam"][j] * joints[j]["scale"] for j in range(n)]
    # the region depends on the premises alone (c, lambda_j s_j, V_j, gains, sections): re-derived bit for bit
    region = region_of_attraction(joints[0]["controller"], [e["gains"] for e in joints], [e["terms"] for e in joints],
                                  [e["coefficients"] for e in joints], [e["section"] for e in joints], lam_s, c)
    for j, ent in enumerate(joints):
        for key in REGION_KEYS:
            claims.append(compare(f"region joint {ent['joint']} {key}", rec["region"][key][j], region[key][j], True))
    proofs = []
    for ent in joints:
        say(f"joint {ent['joint']} of {n}: re-proving (budget {budget.max_boxes} boxes)")
        p = prove_joint(ent["controller"], ent["gains"], ent["terms"], ent["coefficients"], ent["b_range"],
                        ent["delta"], ent["alpha"], ent["eta"], budget, ent["section"], ent["rate_target"],
                        prem["velocity_terms"] == "e2")
        proofs.append(p)
        out.append({"joint": ent["joint"], "proven": p.proven, "reason": p.reason, "n_boxes": p.n_boxes})
        if not p.proven:
            problems.append(f"joint {ent['joint']}: {p.reason}")
    if problems:
        return res
    say("model bounds on the box of W <= c under the recorded loop (the level claim)")
    model = build_model(load_robot(prem["robot_file"], freeze=prem.get("robot_frozen"), origin="robot.robot_frozen"))
    gains = {k: np.array([ent["gains"][k] for ent in joints]) for k in ("k1", "k2", "k3")}
    gs = GainSet(joints[0]["controller"], gains, None, "<certificate>")
    caps = ([float(e["b_range"][0]) for e in joints], [float(e["b_range"][1]) for e in joints])
    caps = (np.array(caps[0]), np.array(caps[1])), np.array(robot["beta_cap"], float), \
        np.array([float(e["delta"]) for e in joints])
    chk = RegionCheck(model, get_scenario(prem["scenario"], model.n), prem["uncertainty_scale"],
                      prem["compensation"], gs, [e["section"] for e in joints], lam_s,
                      [p.v_min for p in proofs], m, caps, prem["disturbance"],
                      velocity_premise(proofs, prem["velocity_terms"] == "e2"))
    claims.append(_level_claim(chk, c, lam_s, [p.v_min for p in proofs], m, caps[2]))
    for ent, p in zip(joints, proofs):
        claims.append(compare(f"rate kappa_{ent['joint']} of joint {ent['joint']}", ent["rate"], p.kappa, True))
    # after the level claim chk's last closed region is that of the recorded c (its velocity shares)
    kappa, T = rate_and_settling_time(adjusted_rates([p.kappa for p in proofs], chk.shares), lam_s, m, c)
    claims.append(compare("rate kappa of W", rec["kappa"], kappa, True))
    claims.append(compare("settling time bound T (s)", rec["settling_time_bound"], T, False))
    problems += [cl.text() for cl in claims if not cl.accepted]
    res["proven"] = not problems
    return res


def _level_claim(chk, c: float, lam_s, v_min, m: int, delta_cap):
    """The level c against the largest level the premises give (the verdict's own fixed point, re-run);
    a recorded c other than that one is also checked directly (the region of W <= c must close)."""
    from dataclasses import replace

    from .claims import compare
    from .verdict import fixed_point_level

    c_ok, _ = fixed_point_level(chk, lam_s, v_min, m)
    if c_ok is None:
        cmp = compare("level c", c, 0.0, True)
        return replace(cmp, note="(the region does not close even at the smallest level: "
                                 + "; ".join(chk.last_fail[4]) + ")")
    cmp = compare("level c", c, c_ok, True)
    if c != c_ok and not chk(c):   # chk(c_ok) held last: chk.last_ok is its record
        return replace(cmp, status="rejected", note="(on the box of W <= c the model bounds leave the proven "
                                                   "capacities: " + "; ".join(chk.last_fail[4]) + ")")
    if not cmp.accepted:
        return replace(cmp, note="(its region closes, but the fixed point of the premises ends below it)")
    _, _, mb, D, _ = chk.last_ok
    return replace(cmp, note="(on the box of W <= c the model bounds stay within the proven capacities: b in "
                             f"[{min(mb.b_lo):.6g}, {max(mb.b_hi):.6g}], |delta| bounds "
                             + ", ".join(f"{d:.4g}" for d in D) + " <= the proven "
                             + ", ".join(f"{d:.4g}" for d in delta_cap) + ")")
