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
necessary condition is at exactly k3, and recomputes the ratio; it trusts no recorded number.  The
objects are read, with the rest of the file, by :func:`.certificate.read_bracket`.
"""

from __future__ import annotations

from .certificate import entry_json, write_certificate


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
