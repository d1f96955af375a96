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
from typing import Callable, List, Optional

from ..errors import InputError
from .candidates import FAMILIES, family_terms
from .deltas import check_range
from .independent.replay import Replay, recorded_leaves, replay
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


#: ``progress(name, done, total)``: ``done`` of the ``total`` recorded leaf boxes of the replay ``name`` checked
Progress = Optional[Callable[[str, int, int], None]]


def _tree(ent):
    return ent["proof"].tree if ent["proof"] is not None else None


def replay_entry(ent, progress=None) -> Replay:
    """The independent replay of the proof tree one entry records (no tree: not proven);
    ``progress(done, total)``: optional, called as the recorded boxes are checked."""
    terms = [(t.powers, t.kinds) for t in ent["terms"]]
    return replay(ent["controller"], ent["gains"], ent["delta"], terms, ent["coefficients"],
                  COORDINATES[ent["controller"]], _tree(ent), progress)


def _named(progress: Progress, name: str):
    return None if progress is None else (lambda done, total: progress(name, done, total))


def _joint_name(ent) -> str:
    return f"joint {ent['joint']}"


def _proven_end_name(b) -> str:
    return f"bracket of joint {b['joint']}, proven end"


def replays(entries, brackets=()) -> dict:
    """{name: recorded leaf boxes} of every replay :func:`check` and :func:`check_brackets` do, in order
    (the names their ``progress`` gets): the whole work of checking a certificate, known before it."""
    out = {_joint_name(ent): recorded_leaves(_tree(ent)) for ent in entries}
    out.update({_proven_end_name(b): recorded_leaves(_tree(b["proven_certificate"]))
                for b in brackets if b["proven_certificate"] is not None})
    return out


def check(entries, progress: Progress = None) -> List[CheckedJoint]:
    """Replay every entry of :func:`exo_verify.lyapunov.certificate.read_certificate` (validated by
    :func:`validate_entries`).  ``progress(name, done, total)``: optional (names: :func:`replays`)."""
    out = []
    for ent in entries:
        res = replay_entry(ent, _named(progress, _joint_name(ent)))
        out.append(CheckedJoint(ent, res, None if res.ok else res.problem))
    return out


@dataclass
class CheckedBracket:
    """One bracket of a certificate: the replay of its proven end and of its witness, and the problems."""

    bracket: dict
    proven: Optional[Replay]
    witness_text: Optional[str]
    problems: List[str]

    @property
    def ok(self) -> bool:
        return not self.problems


def _same_problem(b, other: dict, what: str) -> Optional[str]:
    if other.get("controller") != b["controller"]:
        return f"{what}: controller {other.get('controller')!r} is not the bracket's {b['controller']!r}"
    g = other.get("gains")
    if not isinstance(g, dict) or any(g.get(k) != b["gains"][k] for k in ("k1", "k2", "k3")):
        return f"{what}: gains {g!r} are not the bracket's {b['gains']!r}"
    return None


def _check_proven_end(b, problems, progress: Progress = None) -> Optional[Replay]:
    ent = b["proven_certificate"]
    if ent is None:
        return None
    for prob in (_same_problem(b, ent, "proven end"),
                 None if ent["joint"] == b["joint"]
                 else f"proven end: joint {ent['joint']} in the bracket of {b['joint']}",
                 None if ent["delta"] == b["proven"] else f"proven end: proof at delta {ent['delta']!r}, "
                                                          f"bracket says {b['proven']!r}"):
        if prob:
            problems.append(prob)
    validate_entries([ent])
    res = replay_entry(ent, _named(progress, _proven_end_name(b)))
    if not res.ok:
        problems.append(f"proven end not proven by the replay: {res.problem}")
    return res


def validate_brackets(brackets) -> None:
    """InputError for a bracket :func:`check_brackets` would refuse as unusable input (a proven end out of
    range or falsely labelled, a malformed witness), found before any replay."""
    for b in brackets:
        if b["proven_certificate"] is not None:
            validate_entries([b["proven_certificate"]])
        if b["refuted_by"] == "witness":
            from .independent.witness_replay import check_format  # SciPy: only for a file with a witness

            try:
                check_format(b["witness"])
            except ValueError as exc:
                raise InputError(f"bracket of joint {b['joint']}: witness: {exc}") from None


def _check_refuted_end(b, problems) -> Optional[str]:
    if b["refuted_by"] == "necessary condition":
        if b["refuted"] != b["gains"]["k3"]:
            problems.append(f"refuted end by the necessary condition must be k3 = {b['gains']['k3']!r}, "
                            f"not {b['refuted']!r}")
        return None
    if b["refuted_by"] != "witness":
        return None
    from .independent.witness_replay import replay_witness

    w = b["witness"]
    prob = _same_problem(b, w, "witness")
    if prob:
        problems.append(prob)
    if w.get("delta") != b["refuted"]:
        problems.append(f"witness: at delta {w.get('delta')!r}, bracket says refuted {b['refuted']!r}")
    try:
        ok, text = replay_witness(w)
    except ValueError as exc:
        raise InputError(f"bracket of joint {b['joint']}: witness: {exc}") from None
    if not ok:
        problems.append(f"witness rejected by the replay: {text}")
    return text


def check_brackets(brackets, proven_entries=(), progress: Progress = None) -> List[CheckedBracket]:
    """Replay both ends of every bracket of :func:`.certificate.read_certificate_full`.

    ``proven_entries``: the file's joint entries that the replay proved.  A refuted end at or below a
    Delta at which the same controller and gains are proven anywhere in the file (an entry, or the
    replayed proven end of any bracket) contradicts that proof, and the bracket is not confirmed.
    ``progress(name, done, total)``: optional, for the replays of the proven ends (:func:`replays`).
    """
    out = []
    for b in brackets:
        problems: List[str] = []
        proven = _check_proven_end(b, problems, progress)
        text = _check_refuted_end(b, problems)
        p, r = b["proven"], b["refuted"]
        if p is not None and r is not None:
            if not p < r:
                problems.append(f"proven end {p!r} is not below the refuted end {r!r}")
            if b["ratio"] is None or abs(b["ratio"] - r / p) > 1e-12 * (r / p):
                problems.append(f"ratio {b['ratio']!r} is not refuted / proven = {r / p!r}")
        elif b["ratio"] is not None:
            problems.append("ratio given without both ends")
        out.append(CheckedBracket(b, proven, text, problems))
    proofs = list(proven_entries) + [c.bracket["proven_certificate"] for c in out
                                     if c.proven is not None and c.proven.ok]
    for c in out:
        c.problems.extend(_contradicted_by(c.bracket, proofs))
    return out


def _contradicted_by(b, proofs) -> List[str]:
    """Problems: proofs of the bracket's controller and gains at a Delta at or above its refuted end."""
    r = b["refuted"]
    if r is None:
        return []
    return [f"refuted end {r!r} is not above a proof of the same gains at Delta = {ent['delta']!r} "
            f"(joint {ent['joint']} of this file): a refutation cannot lie below a proof"
            for ent in proofs if _same_problem(b, ent, "") is None and ent["delta"] >= r]
