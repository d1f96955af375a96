"""Checking a certificate file: the last stage, and the one a third party runs.

:func:`check` replays the proof each entry records (its bisection tree) with the independent
checker of :mod:`.independent`: a second transcription of the error systems, V-dot derived again in
SymPy with exact rationals, and exact rational bounds on every recorded leaf box.  It shares with
the prover only the file parser (:mod:`.certificate`) and the catalogue of term families (to check
the family label); no recorded number (margin, bounds, box count) is trusted, and the checker does
no search: a claim whose recorded boxes do not prove it is not accepted, whatever wrote it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

from ..errors import InputError
from .candidates import FAMILIES, family_terms
from .deltas import check_range
from .independent.replay import Replay, replay
from .terms import COORDINATES


@dataclass
class CheckedJoint:
    """One certificate entry, the replay of its recorded proof and the problem found (None: proven)."""

    entry: dict
    result: Replay
    problem: Optional[str]

    @property
    def ok(self) -> bool:
        return self.problem is None


def family_label(entry) -> str:
    """The family label of ``entry`` as printed: a catalogued name only when the terms are that family's;
    InputError when the label names a catalogued family whose terms differ."""
    label, controller, terms = entry["family"], entry["controller"], set(entry["terms"])
    match = [f for f in FAMILIES if set(family_terms(controller, f)) == terms]
    if label in FAMILIES and label not in match:
        actual = f"they are the terms of {match[0]}" if match else "they are not a catalogued family"
        raise InputError(f"joint {entry['joint']}: family label '{label}' does not match its "
                         f"{len(terms)} terms ({actual})")
    return label if label in FAMILIES else f"'{label}' (a label, not a catalogued family)"


def validate_entries(entries) -> None:
    """InputError for an entry outside what verify accepts: Delta or gains out of range, a false label."""
    for ent in entries:
        check_range(ent["controller"], ent["gains"], ent["delta"], ent["joint"])
        family_label(ent)


def check(entries) -> List[CheckedJoint]:
    """Replay every entry of :func:`exo_verify.lyapunov.certificate.read_certificate` (validated by
    :func:`validate_entries`)."""
    out = []
    for ent in entries:
        terms = [(t.powers, t.kinds) for t in ent["terms"]]
        tree = ent["proof"].tree if ent["proof"] is not None else None
        res = replay(ent["controller"], ent["gains"], ent["delta"], terms, ent["coefficients"],
                     COORDINATES[ent["controller"]], tree)
        out.append(CheckedJoint(ent, res, None if res.ok else res.problem))
    return out
