"""Robot certificates (format ``exo-verify-certificate/2``) and their checker.

A robot certificate holds every premise of a proven robot-level verdict (docs/robot_level.md):
per joint the exact coefficients of V_j, the vertices of b, the D and the pair (alpha^, eta^) its
proof covers, and its scaling s_j; for the robot the scenario, the uncertainty scale, the robot
file, the degree m, the weights lambda_j, the Young splits eps_ji, the coupling bounds beta_cap the
small-gain check used, and the level c.  :func:`check_robot` trusts none of the recorded results:
it re-proves every joint (:func:`.joint_proof.prove_joint`), redoes the exact small-gain check from
the recorded numbers, recomputes the region of W <= c from the re-proven v_min and re-derives the
model bounds on it (:func:`.model_bounds.model_bounds` on the robot file) before it accepts.
Format-1 files (per-joint certificates) keep their own reader and checker.
"""

from __future__ import annotations

import json
import os
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...validation import json_unique_keys
from ..certificate import fraction_str, parse_rational
from ..terms import COORDINATES, Term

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
                       "section": [float(v) for v in p.section],
                       "recorded": {"v_min": p.v_min, "v_max": p.v_max, "phi_max": p.phi_max,
                                    "kappa": p.kappa, "n_boxes": p.n_boxes}})
    sg_eps = rep.small_gain_eps
    robot = {"robot_file": None if model.robot.source == _default_source() else str(model.robot.source),
             "scenario": scenario.name, "uncertainty_scale": rep.uncertainty_scale,
             **({"notes": list(model.robot.notes)} if model.robot.notes else {}),
             "compensation": rep.compensation, "degree": rep.degree, "level": rep.level,
             "lambda": [_f(v) for v in rep.lam], "eps": [[None if e is None else _f(e) for e in row] for row in sg_eps],
             "beta_cap": [[float(v) for v in row] for row in rep.beta_cap],
             "recorded": {"settling_time_bound": rep.settling_time_bound, "region": rep.initial_box}}
    return {"format": FORMAT2, "joints": joints, "robot": robot}


def _default_source() -> str:
    from ...symbolic_model.robot import default_robot_path

    return str(default_robot_path())


def write_robot_certificate(path, rep, gainset, model, scenario) -> None:
    """Write the robot certificate atomically (temporary file, then rename)."""
    text = json.dumps(robot_certificate_json(rep, gainset, model, scenario), indent=1, allow_nan=False) + "\n"
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".cert-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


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
    return {"joint": obj["joint"], "controller": controller, "gains": {k: float(v) for k, v in g.items()},
            "family": obj["family"], "terms": terms, "coefficients": coeffs, "b_range": b_range,
            "section": tuple(float(v) for v in sec), **vals}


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
        robot = dict(robot, lam=[parse_rational(v, "robot.lambda") for v in robot["lambda"]],
                     eps_exact=[[None if e is None else parse_rational(e, "robot.eps") for e in row]
                                for row in robot["eps"]])
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"certificate {path}: malformed robot certificate ({exc})") from None
    except InputError as exc:
        raise InputError(f"certificate {path}: {exc}") from None
    return joints, robot


def check_robot(joints, robot, budget=None) -> dict:
    """Re-prove a robot certificate; {"proven": bool, "problems": [...], "joints": [...]}."""
    from ...gains import GainSet
    from ...simulate.scenarios import get_scenario
    from ...symbolic_model import build_model
    from ..proof import ProofBudget
    from .joint_proof import prove_joint
    from .small_gain import exact_constants
    from .verdict import RegionCheck

    budget = budget or ProofBudget()
    m, problems, out = int(robot["degree"]), [], []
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
        return {"proven": False, "problems": problems, "joints": out}
    proofs = []
    for ent in joints:
        p = prove_joint(ent["controller"], ent["gains"], ent["terms"], ent["coefficients"], ent["b_range"],
                        ent["delta"], ent["alpha"], ent["eta"], budget, ent["section"])
        proofs.append(p)
        out.append({"joint": ent["joint"], "proven": p.proven, "reason": p.reason, "n_boxes": p.n_boxes})
        if not p.proven:
            problems.append(f"joint {ent['joint']}: {p.reason}")
    if problems:
        return {"proven": False, "problems": problems, "joints": out}
    model = build_model(robot.get("robot_file"))
    n = len(joints)
    gains = {k: np.array([ent["gains"][k] for ent in joints]) for k in ("k1", "k2", "k3")}
    gs = GainSet(joints[0]["controller"], gains, None, "<certificate>")
    lam_s = [robot["lam"][j] * joints[j]["scale"] for j in range(n)]
    caps = ([float(e["b_range"][0]) for e in joints], [float(e["b_range"][1]) for e in joints])
    caps = (np.array(caps[0]), np.array(caps[1])), np.array(robot["beta_cap"], float), \
        np.array([float(e["delta"]) for e in joints])
    chk = RegionCheck(model, get_scenario(robot["scenario"], model.n), float(robot["uncertainty_scale"]),
                 bool(robot["compensation"]), gs, [e["section"] for e in joints], lam_s,
                 [p.v_min for p in proofs], m, caps)
    if not chk(float(robot["level"])):
        problems += chk.last_fail[4]
    return {"proven": not problems, "problems": problems, "joints": out}
