"""The premises of a robot certificate (format 2): what its claims assume, written and validated.

A robot-level claim (the region, the level, the rates, T) holds for one closed loop and one set of
initial states; the certificate names all of it (docs/robot_level.md, section 7):

* ``robot_file`` (null: the shipped default robot), ``robot_name`` and ``robot_sha256``, the sha256
  of the description file's bytes (the shipped file too); for a URDF also
  ``robot_uncertainty_sha256``, that of the uncertainty file beside it (null: none, so the default
  uncertainty applies); ``robot_frozen`` ({joint: value}) when joints of a URDF are frozen (its side
  file's ``freeze`` or ``--freeze-joints``), absent otherwise;
* ``scenario`` (the desired trajectory), ``disturbance`` (eq. 31 on or off), ``compensation``
  (tau = M_nom u + h_nom or M_nom u), ``uncertainty_scale`` (times the robot file's block);
* ``initial_integral_state``: the rule :data:`INITIAL_STATE_RULE` the region assumes of L(0);
* ``families``: the ``--family`` option, the families it tries in order, and the one used.

:func:`read_premises` refuses (InputError, exit 2, one line naming the field) a missing or
malformed premise, an unknown scenario or rule; :func:`check_robot_files` refuses a robot file
whose sha256 (or name) is not the recorded one.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

from ...defaults import ROBOT_FAMILIES
from ...errors import InputError
from ...simulate.scenarios import SCENARIOS, get_scenario
from .joint_certificates import FAMILIES_AUTO, FAMILIES_AUTO_BEFORE
from .velocity_terms import VELOCITY_TERMS  # ``velocity_terms``: optional, a file without it used delta

#: what the region of attraction assumes of the integral state L(0) (docs/robot_level.md, section 5)
INITIAL_STATE_RULE = ("|e3_j(0)| <= region.e3_max[j] for every joint j, where e3(0) = B L(0) + a - ddq_d(0) at "
                      "t = 0 with B = M^-1 M_nom and a = M^-1 (c h_nom - h - F) of the true plant (c = 1 with "
                      "compensation, F of eq. 31 when the disturbance is on); on the exact model "
                      "L(0) = B^-1 (ddq_d(0) - a) gives e3(0) = 0")
#: the same rule when the velocity terms stay in the e2 equation (docs/robot_level.md, section 9)
INITIAL_STATE_RULE_E2 = ("|e3_j(0)| <= region.e3_max[j] for every joint j, where e3(0) = B L(0) + a - ddq_d(0) at "
                         "t = 0 with B = M^-1 M_nom and a = M^-1 (c h_nom - h - F) of the true plant taken at the "
                         "desired velocity dq_d(0) (c = 1 with compensation, F of eq. 31 when the disturbance is "
                         "on); on the exact model L(0) = B^-1 (ddq_d(0) - a) gives e3(0) = 0")
#: premise fields of the robot block (every one required)
PREMISES = ("robot_file", "robot_name", "robot_sha256", "scenario", "disturbance", "compensation",
            "uncertainty_scale", "initial_integral_state", "families")


def _sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _robot_path(robot_file):
    from ...symbolic_model.robot import default_robot_path

    return default_robot_path() if robot_file is None else Path(robot_file)


def _is_urdf(robot_file) -> bool:
    return robot_file is not None and str(robot_file).lower().endswith(".urdf")


def robot_digests(robot_file) -> dict:
    """``robot_sha256`` of the description file (None: the shipped default) and, for a URDF,
    ``robot_uncertainty_sha256`` of the uncertainty file beside it (None when there is none)."""
    out = {"robot_sha256": _sha256(_robot_path(robot_file))}
    if _is_urdf(robot_file):
        from ...symbolic_model.urdf import uncertainty_file

        side = uncertainty_file(robot_file)
        out["robot_uncertainty_sha256"] = _sha256(side) if side.is_file() else None
    return out


def premises_json(rep, model, scenario) -> dict:
    """The premise fields of the robot block for the proven report ``rep`` on ``model``."""
    from ...symbolic_model.robot import default_robot_path

    source = str(model.robot.source)
    robot_file = None if source == str(default_robot_path()) else source
    option, candidates = rep.families
    used = sorted({jr.family for jr in rep.joints})
    if len(used) != 1:
        raise ValueError(f"a robot certificate needs one family for every joint, got {used}")
    frozen = {"robot_frozen": dict(model.robot.frozen)} if model.robot.frozen else {}
    return {"robot_file": robot_file, "robot_name": model.robot.name, **robot_digests(robot_file), **frozen,
            "scenario": scenario.name, "disturbance": bool(rep.disturbance), "compensation": bool(rep.compensation),
            "uncertainty_scale": float(rep.uncertainty_scale),
            "velocity_terms": "e2" if rep.velocity_in_e2 else "delta",
            "initial_integral_state": INITIAL_STATE_RULE_E2 if rep.velocity_in_e2 else INITIAL_STATE_RULE,
            "families": {"option": option, "candidates": list(candidates), "used": used[0]}}


def _hex(x, where):
    if not (isinstance(x, str) and len(x) == 64 and all(ch in "0123456789abcdef" for ch in x)):
        raise InputError(f"robot.{where}: expected a sha256 (64 lowercase hexadecimal digits), got {x!r}")
    return x


def read_premises(robot: dict, joints: list) -> dict:
    """The validated premises of a robot block (InputError naming the field; see the module docstring)."""
    missing = [k for k in PREMISES if k not in robot]
    if _is_urdf(robot.get("robot_file")) and "robot_uncertainty_sha256" not in robot:
        missing.append("robot_uncertainty_sha256")
    if missing:
        raise InputError(f"robot: missing premise field(s) {', '.join(missing)} (a robot certificate without "
                         f"them cannot be checked soundly; write it again with exo-verify robot --certificate)")
    rf = robot["robot_file"]
    if rf is not None and not (isinstance(rf, str) and rf):
        raise InputError(f"robot.robot_file: expected a file name or null (the shipped robot), got {rf!r}")
    if not isinstance(robot["robot_name"], str):
        raise InputError(f"robot.robot_name: expected a string, got {robot['robot_name']!r}")
    out = {"robot_file": rf, "robot_name": robot["robot_name"], "robot_sha256": _hex(robot["robot_sha256"],
                                                                                        "robot_sha256")}
    if _is_urdf(rf):
        side = robot["robot_uncertainty_sha256"]
        out["robot_uncertainty_sha256"] = None if side is None else _hex(side, "robot_uncertainty_sha256")
    if robot.get("robot_frozen") is not None:
        from ...robot_identity import read_frozen

        out["robot_frozen"] = read_frozen(robot["robot_frozen"], "robot.robot_frozen")
    if robot["scenario"] not in SCENARIOS:
        raise InputError(f"robot.scenario: unknown scenario {robot['scenario']!r} (known: {', '.join(SCENARIOS)})")
    try:
        get_scenario(robot["scenario"], len(joints))
    except InputError as exc:
        raise InputError(f"robot.scenario: {exc}") from None
    for key in ("disturbance", "compensation"):
        if not isinstance(robot[key], bool):
            raise InputError(f"robot.{key}: expected true or false, got {robot[key]!r}")
    s = robot["uncertainty_scale"]
    if isinstance(s, bool) or not isinstance(s, (int, float)) or not (math.isfinite(s) and 0 <= s <= 1):
        raise InputError(f"robot.uncertainty_scale: expected a number in [0, 1], got {s!r}")
    velocity = robot.get("velocity_terms", "delta")
    if velocity not in VELOCITY_TERMS:
        raise InputError(f"robot.velocity_terms: expected one of {', '.join(VELOCITY_TERMS)}, got {velocity!r}")
    rule = INITIAL_STATE_RULE_E2 if velocity == "e2" else INITIAL_STATE_RULE
    if robot["initial_integral_state"] != rule:
        raise InputError(f"robot.initial_integral_state: unknown rule {robot['initial_integral_state']!r} (with "
                         f"velocity_terms {velocity} this checker derives the region under the rule {rule!r})")
    out.update(scenario=robot["scenario"], disturbance=robot["disturbance"], compensation=robot["compensation"],
               uncertainty_scale=float(s), velocity_terms=velocity, initial_integral_state=rule,
               families=_families(robot["families"], joints))
    return out


def _families(fam, joints) -> dict:
    from ..candidates import family_terms

    if not isinstance(fam, dict) or set(fam) != {"option", "candidates", "used"}:
        raise InputError("robot.families: expected an object with option, candidates and used")
    if fam["option"] not in ROBOT_FAMILIES:
        raise InputError(f"robot.families.option: expected one of {', '.join(ROBOT_FAMILIES)}, got {fam['option']!r}")
    tried = list(FAMILIES_AUTO) if fam["option"] == "auto" else [fam["option"]]
    if fam["option"] == "auto" and fam["candidates"] == list(FAMILIES_AUTO_BEFORE):
        tried = list(FAMILIES_AUTO_BEFORE)      # written when auto tried gf6, gf5, gf4 only
    if fam["candidates"] != tried:
        raise InputError(f"robot.families.candidates: the option {fam['option']} tries {', '.join(tried)}, the "
                         f"certificate says {fam['candidates']!r}")
    if fam["used"] not in tried:
        raise InputError(f"robot.families.used: {fam['used']!r} is not among the candidates {', '.join(tried)}")
    for i, ent in enumerate(joints):
        if ent["family"] != fam["used"] or set(ent["terms"]) != set(family_terms(ent["controller"], fam["used"])):
            raise InputError(f"joints[{i}].family: joint {ent['joint']} is not a {fam['used']} "
                             f"certificate (label {ent['family']!r}, {len(ent['terms'])} terms), but "
                             f"robot.families.used says {fam['used']}")
    return {"option": fam["option"], "candidates": tried, "used": fam["used"]}


def check_robot_files(prem: dict):
    """The robot description of the recorded robot file (its frozen joints applied); InputError
    unless the file (and a URDF's uncertainty file) has the recorded sha256 and the robot the
    recorded name."""
    from ...symbolic_model import load_robot

    rf = prem["robot_file"]
    what = f"the shipped default robot ({_robot_path(rf)})" if rf is None else f"robot file {rf}"
    try:
        got = robot_digests(rf)
    except OSError as exc:
        raise InputError(f"robot.robot_file: cannot read {what} ({exc.strerror or exc})") from None
    if got["robot_sha256"] != prem["robot_sha256"]:
        raise InputError(f"robot.robot_sha256: the certificate records sha256 {prem['robot_sha256']} for {what}, "
                         f"but that file has sha256 {got['robot_sha256']}")
    if _is_urdf(rf) and got["robot_uncertainty_sha256"] != prem["robot_uncertainty_sha256"]:
        from ...symbolic_model.urdf import uncertainty_file

        raise InputError(f"robot.robot_uncertainty_sha256: the certificate records {prem['robot_uncertainty_sha256']} "
                         f"for {uncertainty_file(rf)}, but it is {got['robot_uncertainty_sha256'] or 'absent'}")
    robot = load_robot(rf, freeze=prem.get("robot_frozen"), origin="robot.robot_frozen")
    if robot.name != prem["robot_name"]:
        raise InputError(f"robot.robot_name: the certificate records {prem['robot_name']!r}, but {what} is "
                         f"named {robot.name!r}")
    return robot


def proof_premise_lines(joints: list, robot: dict) -> list:
    """One printed line per joint's proof premises, and one for the small-gain weights."""
    def g(x):
        return f"{float(x):.6g}"

    lines = [f"premise joint {e['joint']}: k1={e['gains']['k1']!r} k2={e['gains']['k2']!r} k3={e['gains']['k3']!r}, "
             f"V_j of {len(e['terms'])} terms with exact coefficients, section "
             f"({', '.join(g(v) for v in e['section'])}), b in [{g(e['b_range'][0])}, {g(e['b_range'][1])}], "
             f"|delta| <= D = {g(e['delta'])}, proven pair "
             f"(alpha^, eta^) = ({g(e['alpha'])}, {g(e['eta'])}), scaling s = {g(e['scale'])}, rate target "
             f"kappa* = {g(e['rate_target'])}" for e in joints]
    beta = max((float(v) for row in robot["beta_cap"] for v in row), default=0.0)
    lines.append(f"premise small gain: lambda = ({', '.join(g(v) for v in robot['lam'])}), coupling bounds |B_ji| <= "
                 f"beta_cap (largest {beta:.6g}), Young splits eps_ji as recorded (exact rationals)")
    return lines


def premise_lines(prem: dict, controller: str, degree: int) -> list:
    """One printed line per premise of the loop and the initial states."""
    rf = prem["robot_file"]
    lines = [f"premise robot: {prem['robot_name']!r}, "
             + ("the shipped default robot" if rf is None else f"file {rf}")
             + f", sha256 {prem['robot_sha256']} (matches the file)"]
    if "robot_uncertainty_sha256" in prem:
        side = prem["robot_uncertainty_sha256"]
        lines.append("premise URDF uncertainty file: " + (f"sha256 {side} (matches the file)" if side else
                                                          "none (the default uncertainty)"))
    if prem.get("robot_frozen"):
        lines.append("premise frozen joints: " + ", ".join(f"{k} = {v!r}" for k, v in prem["robot_frozen"].items()))
    fam = prem["families"]
    lines += [f"premise scenario: {prem['scenario']}",
              f"premise eq. 31 disturbance: {'on' if prem['disturbance'] else 'off'}",
              "premise compensation: " + ("on (tau = M_nom u + C_nom dq + G_nom)" if prem["compensation"]
                                          else "off (tau = M_nom u)"),
              f"premise uncertainty scale: {prem['uncertainty_scale']!r} x the robot file's uncertainty block",
              "premise velocity terms: " + ("kept in the e2 equation (e3 takes a at the desired velocity)"
                                            if prem["velocity_terms"] == "e2" else "differentiated into delta"),
              f"premise initial integral state: {prem['initial_integral_state']}",
              f"premise families: option {fam['option']} (tries {', '.join(fam['candidates'])}), {fam['used']} "
              f"used for every joint",
              f"premise controller {controller}, common degree m = {degree}"]
    return lines
