"""Certificate files: the exact Lyapunov coefficients of every certified joint, as JSON.

Layout (format ``exo-verify-certificate/1``)::

    {"format": "exo-verify-certificate/1",
     "joints": [{"joint": 1, "controller": "dic", "gains": {"k1": 30.0, "k2": 15.0, "k3": 10.0},
                 "delta": 1.0, "family": "gf5", "coordinates": ["e1", "e2", "e3"],
                 "terms": [{"e1": ["4/3", "abs"], "e2": ["0", "abs"], "e3": ["0", "abs"]}, ...],
                 "coefficients": ["12345/67108864", ...],
                 "proof": {"proven": true, "margin": 1.2e-06, "v_min": ..., "vdot_max": ...,
                           "n_boxes": 1234, "seconds": 1.5, "reason": "...",
                           "tree": {"section": [a1, a2, a3], "half": true,
                                    "roots": ["0LL", "L", ...]}} or null,
                 "evidence": {...free-form...}}],
     "robot": {"name": "exo5-upper-limb", "file": null, "sha256": "7cb3...", "uncertainty_sha256": null}}

Gains and delta are JSON numbers written with Python's shortest round-trip repr, so the exact
binary floats that were proven are read back bit for bit.  Coefficients are exact rationals
"p/q" (or "p").  The ``proof`` block records what the writer proved; its ``tree`` is the proof
itself: the section's x half-widths, whether only the faces x_k = +a_k are covered, and per
initial box the bisection tree in pre-order (``0``/``1``/``2`` halve along that coordinate, ``L``
a leaf; :mod:`exo_verify.lyapunov.proof.tree`).  ``exo-verify check`` trusts none of the numbers
and replays every leaf box with its own derivation and arithmetic
(:mod:`exo_verify.lyapunov.independent`).  ``robot`` (:mod:`exo_verify.robot_identity`) names the
robot the certificate belongs to (``check`` compares it with ``--robot``); a file without it, written
before the record existed, is read.

:func:`read_certificate` validates strictly and raises :class:`InputError` naming the field.
"""

from __future__ import annotations

import json
import math
import re
from fractions import Fraction

from ..errors import InputError
from ..files import atomic_write
from ..robot_identity import read_record
from ..validation import json_unique_keys
from .proof import ProofResult
from .terms import COORDINATES, Term

FORMAT = "exo-verify-certificate/1"
_TOP_KEYS = {"format", "joints", "brackets", "robot"}
#: ``robot=`` of the writers: the record of the shipped robot (``verify`` and ``bracket`` run on it)
SHIPPED = "shipped"
_REQUIRED = {"joint", "controller", "gains", "delta", "family", "terms", "coefficients"}
_OPTIONAL = {"coordinates", "proof", "evidence"}
_GAIN_NAMES = ("k1", "k2", "k3")
_RATIONAL = re.compile(r"^[+-]?\d+(/\d+)?$")
_PROOF_NUMBERS = ("margin", "v_min", "vdot_max", "seconds")
_TREE = re.compile(r"^[012L]+$")
#: largest joint number a certificate may carry (a robot has far fewer joints)
MAX_JOINT = 1000
_BRACKET_FIELDS = {"joint", "controller", "gains", "proven", "refuted", "ratio", "refuted_by",
                   "proven_certificate", "witness"}
REFUTED_BY = ("necessary condition", "witness")


def _finite_or_none(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _proof_json(proof: ProofResult | None):
    if proof is None:
        return None
    return {"proven": bool(proof.proven), "margin": _finite_or_none(proof.margin),
            "v_min": _finite_or_none(proof.v_min), "vdot_max": _finite_or_none(proof.vdot_max),
            "n_boxes": int(proof.n_boxes), "seconds": _finite_or_none(proof.seconds),
            "reason": str(proof.reason), "tree": proof.tree}


def _jsonable(obj):
    """Evidence made JSON-safe: numpy scalars/arrays to Python, non-finite floats to None,
    Fractions to "p/q", anything else unknown to its str()."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, Fraction):
        return fraction_str(obj)
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return _jsonable(obj.tolist())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return str(obj)


def fraction_str(c) -> str:
    c = Fraction(c)
    return str(c.numerator) if c.denominator == 1 else f"{c.numerator}/{c.denominator}"


def entry_json(ent, i: int = 0) -> dict:
    """The JSON object of one certificate entry (``i``: its 0-based position, for messages)."""
    controller = ent["controller"]
    if controller not in COORDINATES:
        raise InputError(f"certificate entry {i + 1}: controller '{controller}' has no Lyapunov certificate")
    coords = COORDINATES[controller]
    missing = [k for k in _GAIN_NAMES if k not in ent["gains"]]
    if missing:
        raise InputError(f"certificate entry {i + 1}: gains lack {', '.join(missing)}")
    if len(ent["terms"]) != len(ent["coefficients"]):
        raise InputError(f"certificate entry {i + 1}: {len(ent['terms'])} terms but "
                         f"{len(ent['coefficients'])} coefficients")
    return {
        "joint": int(ent["joint"]),
        "controller": controller,
        "gains": {k: float(ent["gains"][k]) for k in _GAIN_NAMES},
        "delta": float(ent["delta"]),
        "family": str(ent["family"]),
        "coordinates": list(coords),
        "terms": [t.to_json(coords) for t in ent["terms"]],
        "coefficients": [fraction_str(c) for c in ent["coefficients"]],
        "proof": _proof_json(ent.get("proof")),
        "evidence": _jsonable(dict(ent.get("evidence") or {})),
    }


def certificate_json(entries, brackets=None, robot=SHIPPED) -> dict:
    """The JSON object of a certificate for ``entries`` (see :func:`write_certificate`) and, when
    given, ``brackets`` (JSON objects of :mod:`.bracket_certificate`); ``robot``: the robot record
    (:data:`SHIPPED`: the shipped robot's, None: none)."""
    out = {"format": FORMAT, "joints": [entry_json(ent, i) for i, ent in enumerate(entries)]}
    if brackets:
        out["brackets"] = list(brackets)
    if robot == SHIPPED:
        from .robot_record import robot_record

        robot = robot_record(None)
    if robot is not None:
        out["robot"] = read_record(robot, "robot")
    return out


def write_certificate(path, entries, brackets=None, robot=SHIPPED) -> None:
    """Write ``entries`` (list of dicts: joint, controller, gains, delta, family, terms,
    coefficients, proof, evidence), optional ``brackets`` and the ``robot`` record (see
    :func:`certificate_json`) to ``path`` as JSON, atomically (temp file, then rename)."""
    text = json.dumps(certificate_json(entries, brackets, robot), indent=1, allow_nan=False) + "\n"
    atomic_write(path, text, mode=0o644)  # certificates are meant to be checked by anyone


# ------------------------------------------------------------------------------------------
# Reading (strict).
# ------------------------------------------------------------------------------------------

def number(x, where: str, positive: bool = True) -> float:
    """A finite (positive) JSON number as a float; InputError naming ``where`` otherwise."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise InputError(f"{where}: expected a number, got {x!r}")
    try:
        x = float(x)
    except OverflowError:
        raise InputError(f"{where}: an integer of {len(str(abs(x)))} digits is too large for a float") from None
    if not math.isfinite(x) or (positive and x <= 0):
        raise InputError(f"{where}: expected a finite {'positive ' if positive else ''}number, got {x!r}")
    return x


def parse_rational(x, where: str) -> Fraction:
    if not isinstance(x, str) or not _RATIONAL.match(x.strip()):
        raise InputError(f"{where}: expected an exact rational string \"p/q\", got {x!r}")
    if len(x) > 4000:  # Python refuses to parse longer integers (int max str digits)
        raise InputError(f"{where}: rational with {len(x)} characters is too long (at most 4000)")
    try:
        return Fraction(x.strip())
    except ZeroDivisionError:
        raise InputError(f"{where}: zero denominator in {x!r}") from None
    except ValueError as exc:
        raise InputError(f"{where}: not a rational number ({exc})") from None


def _read_proof(obj, where: str):
    if obj is None:
        return None
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected an object or null")
    missing = {"proven", "n_boxes", *_PROOF_NUMBERS} - set(obj)
    extra = set(obj) - {"proven", "n_boxes", "reason", "tree", *_PROOF_NUMBERS}
    if missing:
        raise InputError(f"{where}: missing field(s) {', '.join(sorted(missing))}")
    if extra:
        raise InputError(f"{where}: unknown field(s) {', '.join(sorted(extra))}")
    if not isinstance(obj["proven"], bool):
        raise InputError(f"{where}.proven: expected true or false")
    n = obj["n_boxes"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise InputError(f"{where}.n_boxes: expected a non-negative integer")
    vals = {}
    for k in _PROOF_NUMBERS:
        v = obj[k]
        if v is None:
            vals[k] = float("nan")
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(f"{where}.{k}: expected a number or null")
        else:   # an integer too large for a float is refused, not an OverflowError
            vals[k] = number(v, f"{where}.{k}", positive=False)
    reason = obj.get("reason", "recorded in the certificate")
    if not isinstance(reason, str):
        raise InputError(f"{where}.reason: expected a string")
    return ProofResult(obj["proven"], vals["v_min"], vals["vdot_max"], vals["margin"], n,
                       vals["seconds"], reason, None, _read_tree(obj.get("tree"), f"{where}.tree"))


def _read_tree(obj, where: str):
    if obj is None:
        return None
    if not isinstance(obj, dict) or set(obj) != {"section", "half", "roots"}:
        raise InputError(f"{where}: expected an object with exactly the fields section, half, roots")
    sec = obj["section"]
    if not isinstance(sec, list) or len(sec) != 3:
        raise InputError(f"{where}.section: expected 3 positive numbers")
    section = [number(v, f"{where}.section[{i}]") for i, v in enumerate(sec)]
    if not isinstance(obj["half"], bool):
        raise InputError(f"{where}.half: expected true or false")
    roots = obj["roots"]
    if not isinstance(roots, list) or not all(isinstance(r, str) and _TREE.match(r) for r in roots):
        raise InputError(f"{where}.roots: expected a list of strings of the characters 0, 1, 2, L")
    return {"section": section, "half": obj["half"], "roots": roots}


def read_joint(obj, i: int, where: str = "") -> dict:
    """One entry object, validated (``where``: its place in the file, for messages)."""
    where = where or f"joints[{i}]"
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected an object")
    missing = _REQUIRED - set(obj)
    extra = set(obj) - _REQUIRED - _OPTIONAL
    if missing:
        raise InputError(f"{where}: missing field(s) {', '.join(sorted(missing))}")
    if extra:
        raise InputError(f"{where}: unknown field(s) {', '.join(sorted(extra))}")
    joint = obj["joint"]
    if isinstance(joint, bool) or not isinstance(joint, int) or not 1 <= joint <= MAX_JOINT:
        shown = (joint if not isinstance(joint, int) or abs(joint) < 10 ** 12
                 else f"an integer of {len(str(joint))} digits")
        raise InputError(f"{where}.joint: expected a joint number from 1 to {MAX_JOINT}, got {shown!r}")
    controller = obj["controller"]
    if not isinstance(controller, str) or controller not in COORDINATES:   # a list or object is not hashable
        raise InputError(f"{where}.controller: expected one of {', '.join(COORDINATES)}, got {controller!r}")
    coords = COORDINATES[controller]
    if "coordinates" in obj and obj["coordinates"] != list(coords):
        raise InputError(f"{where}.coordinates: expected {list(coords)} for {controller}")
    gains = obj["gains"]
    if not isinstance(gains, dict) or set(gains) != set(_GAIN_NAMES):
        raise InputError(f"{where}.gains: expected exactly the keys {', '.join(_GAIN_NAMES)}")
    gains = {k: number(gains[k], f"{where}.gains.{k}") for k in _GAIN_NAMES}
    delta = number(obj["delta"], f"{where}.delta")
    family = obj["family"]
    if not isinstance(family, str) or not family:
        raise InputError(f"{where}.family: expected a non-empty string")
    terms, coeffs = obj["terms"], obj["coefficients"]
    if not isinstance(terms, list) or not terms:
        raise InputError(f"{where}.terms: expected a non-empty list")
    if not isinstance(coeffs, list):
        raise InputError(f"{where}.coefficients: expected a list")
    if len(coeffs) != len(terms):
        raise InputError(f"{where}.coefficients: {len(coeffs)} coefficients for {len(terms)} terms")
    terms = [Term.from_json(t, coords, where=f"{where}.terms[{k}]") for k, t in enumerate(terms)]
    if len(set(terms)) != len(terms):
        raise InputError(f"{where}.terms: a term is listed twice")
    coeffs = [parse_rational(c, f"{where}.coefficients[{k}]") for k, c in enumerate(coeffs)]
    evidence = obj.get("evidence", {})
    if evidence is None:
        evidence = {}
    if not isinstance(evidence, dict):
        raise InputError(f"{where}.evidence: expected an object")
    return {"joint": joint, "controller": controller, "gains": gains, "delta": delta, "family": family,
            "terms": terms, "coefficients": coeffs,
            "proof": _read_proof(obj.get("proof"), f"{where}.proof"), "evidence": evidence}


def _positive_or_null(v, where):
    return None if v is None else number(v, where)


def read_bracket(obj, i: int) -> dict:
    """One object of the ``brackets`` list (:mod:`.bracket_certificate`), validated structurally (its
    evidence is replayed by ``check``)."""
    where = f"brackets[{i}]"
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected an object")
    if set(obj) != _BRACKET_FIELDS:
        missing, extra = _BRACKET_FIELDS - set(obj), set(obj) - _BRACKET_FIELDS
        what = f"missing field(s) {', '.join(sorted(missing))}" if missing else \
            f"unknown field(s) {', '.join(sorted(extra))}"
        raise InputError(f"{where}: {what}")
    joint, controller = obj["joint"], obj["controller"]
    if isinstance(joint, bool) or not isinstance(joint, int) or not 1 <= joint <= MAX_JOINT:
        raise InputError(f"{where}.joint: expected a joint number from 1 to {MAX_JOINT}")
    if not isinstance(controller, str) or controller not in COORDINATES:
        raise InputError(f"{where}.controller: expected one of {', '.join(COORDINATES)}")
    gains = obj["gains"]
    if not isinstance(gains, dict) or set(gains) != {"k1", "k2", "k3"}:
        raise InputError(f"{where}.gains: expected exactly the keys k1, k2, k3")
    gains = {k: _positive_or_null(gains[k], f"{where}.gains.{k}") for k in ("k1", "k2", "k3")}
    if any(v is None for v in gains.values()):
        raise InputError(f"{where}.gains: a gain is null")
    out = {"joint": joint, "controller": controller, "gains": gains,
           **{k: _positive_or_null(obj[k], f"{where}.{k}") for k in ("proven", "refuted", "ratio")}}
    by = obj["refuted_by"]
    if by is not None and by not in REFUTED_BY:
        raise InputError(f"{where}.refuted_by: expected one of {', '.join(REFUTED_BY)} or null")
    if (by is None) != (out["refuted"] is None):
        raise InputError(f"{where}: refuted and refuted_by must be both null or both given")
    out["refuted_by"] = by
    pc = obj["proven_certificate"]
    if (pc is None) != (out["proven"] is None):
        raise InputError(f"{where}: proven and proven_certificate must be both null or both given")
    out["proven_certificate"] = None if pc is None else read_joint(pc, i, f"{where}.proven_certificate")
    w = obj["witness"]
    if (w is not None) != (by == "witness"):
        raise InputError(f"{where}: a witness is given exactly when refuted_by is \"witness\"")
    if w is not None and not isinstance(w, dict):
        raise InputError(f"{where}.witness: expected an object")
    out["witness"] = w
    return out


def read_certificate(path) -> list:
    """Entries of the certificate file ``path`` (InputError naming the field when malformed)."""
    return read_certificate_full(path)[0]


def read_certificate_full(path):
    """(entries, brackets) of the certificate file ``path``; brackets read by
    :func:`read_bracket` (an empty list when the file has none)."""
    return read_certificate_parts(path)[:2]


def read_certificate_parts(path):
    """(entries, brackets, robot) of the certificate file ``path``: :func:`read_certificate_full`
    and the robot record (None when the file has none)."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise InputError(f"cannot read certificate {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise InputError(f"certificate {path}: not UTF-8 text") from None

    def _no_constants(name):
        raise InputError(f"certificate {path}: non-finite number {name} is not allowed")

    try:
        obj = json.loads(text, parse_constant=_no_constants,
                         object_pairs_hook=json_unique_keys(f"certificate {path}"))
    except json.JSONDecodeError as exc:
        raise InputError(f"certificate {path}: invalid JSON at line {exc.lineno} column {exc.colno}: "
                         f"{exc.msg}") from None
    except RecursionError:
        raise InputError(f"certificate {path}: nested too deeply to read") from None
    except InputError:   # a duplicate key or NaN, already named (InputError is a ValueError)
        raise
    except ValueError as exc:  # e.g. an integer longer than Python converts (4300 digits)
        raise InputError(f"certificate {path}: unreadable value ({str(exc).splitlines()[0]})") from None
    if not isinstance(obj, dict):
        raise InputError(f"certificate {path}: expected a JSON object at the top level")
    if obj.get("format") != FORMAT:
        raise InputError(f"certificate {path}: format: expected \"{FORMAT}\", got {obj.get('format')!r}")
    extra = set(obj) - _TOP_KEYS
    if extra:
        raise InputError(f"certificate {path}: unknown top-level field(s) {', '.join(sorted(extra))}")
    joints, brackets = obj.get("joints"), obj.get("brackets", [])
    if not isinstance(brackets, list):
        raise InputError(f"certificate {path}: brackets: expected a list")
    if not isinstance(joints, list) or not (joints or brackets):
        raise InputError(f"certificate {path}: joints: expected a non-empty list")
    try:
        entries = [read_joint(j, i) for i, j in enumerate(joints)]
        brackets = [read_bracket(b, i) for i, b in enumerate(brackets)]
    except InputError as exc:
        raise InputError(f"certificate {path}: {exc}") from None
    seen = set()
    for ent in entries:
        if ent["joint"] in seen:
            raise InputError(f"certificate {path}: joint {ent['joint']} is listed twice")
        seen.add(ent["joint"])
    if len({b["joint"] for b in brackets}) != len(brackets):
        raise InputError(f"certificate {path}: a joint has two brackets")
    robot = None if obj.get("robot") is None else read_record(obj["robot"], f"certificate {path}: robot")
    return entries, brackets, robot
