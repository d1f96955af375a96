"""The Delta brackets in a certificate file: each end with what ``exo-verify check`` replays.

An optional top-level ``brackets`` list of format ``exo-verify-certificate/1``, one object per
joint::

    {"joint": 1, "controller": "dic", "gains": {"k1": .., "k2": .., "k3": ..},
     "proven": 23.58 or null, "refuted": 24.8 or null, "ratio": 1.05 or null,
     "refuted_by": "necessary condition" | "witness" | null,
     "proven_certificate": {a joint entry at delta = proven, with its proof tree} or null,
     "witness": {the divergence cycle at delta = refuted (:mod:`.witness_search`, docs/witness.md)} or null}

``check`` replays the proven end's proof tree like any entry, replays the witness's cycle with the
checker's own laws and integrator (:mod:`.independent.witness_replay`), checks that a refutation by the
necessary condition is at exactly k3, and recomputes the ratio; it trusts no recorded number.
"""

from __future__ import annotations

from ..errors import InputError
from .certificate import MAX_JOINT, entry_json, number, read_joint, write_certificate
from .terms import COORDINATES

_FIELDS = {"joint", "controller", "gains", "proven", "refuted", "ratio", "refuted_by", "proven_certificate",
           "witness"}
REFUTED_BY = ("necessary condition", "witness")


def bracket_json(joint: int, controller: str, gains: dict, bracket) -> dict:
    """The JSON object of the :class:`~.bracket.Bracket` of ``joint``."""
    entry = bracket.proven.entry(joint, controller, gains)
    return {"joint": int(joint), "controller": controller, "gains": {k: float(gains[k]) for k in ("k1", "k2", "k3")},
            "proven": bracket.proven.delta, "refuted": bracket.refuted, "ratio": bracket.ratio,
            "refuted_by": bracket.refuted_by,
            "proven_certificate": None if entry is None else entry_json(entry),
            "witness": None if bracket.witness is None else bracket.witness.to_dict()}


def write_bracket_certificate(path, controller: str, items, robot_file=None) -> None:
    """A certificate holding only brackets: ``items`` are (joint (1-based), gains, Bracket); it records the
    robot of ``robot_file`` (None: the shipped robot)."""
    from .robot_record import robot_record

    write_certificate(path, [], [bracket_json(j, controller, g, b) for j, g, b in items],
                      robot=robot_record(robot_file))


def _positive_or_null(v, where):
    return None if v is None else number(v, where)


def read_bracket(obj, i: int) -> dict:
    """One bracket object, validated structurally (its evidence is replayed by ``check``)."""
    where = f"brackets[{i}]"
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected an object")
    if set(obj) != _FIELDS:
        missing, extra = _FIELDS - set(obj), set(obj) - _FIELDS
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
