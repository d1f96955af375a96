"""The Delta bracket of synthesised gains: how much perturbation the chosen gains tolerate.

A synthesis proves each joint's gains at the Delta asked; the honest answer to "how much
perturbation do these gains tolerate" is the joint's bracket (:mod:`exo_verify.lyapunov.bracket`):
the largest Delta with an interval proof and the smallest Delta refuted.  :func:`bracket_chosen`
(and ``synthesise(..., bracket=True)``, on the synthesis's workers) computes it for every
synthesised joint, at the joint's own gains (not scaled from the normalised
set), and attaches it to the joint's report (``report.bracket``), so the JSON of ``search``, the
certificate beside the gains file (its ``brackets``, replayed by ``exo-verify check``) and the
``bracket`` block of the gains file carry it.

The proven end's family ladder starts at the family that proved the joint at its Delta (as
``exo-verify --bracket`` does), that Delta is known to succeed, and the bracket's proofs step down
no further than it: when none holds above it, the joint's own proof at the Delta asked stands for
the proven end (a proof below it would prove less).  Joints with the same gains share
one bracket; the two ends of every bracket are independent jobs run in parallel.
"""

from __future__ import annotations

from typing import Callable, Optional


def _end_job(end: str, controller: str, gains: dict, ladder: list, known_ok, known_family, floor=None):
    """One end of one bracket (a picklable job); ``floor``: the Delta the joint is proven at."""
    from ..lyapunov.bracket import largest_proven_delta, refuted_end

    if end == "proven":
        return largest_proven_delta(controller, ladder, gains, gains["k3"], known_ok, known_family, floor=floor)
    return refuted_end(controller, gains)


def _ladder(family: str, certified_by: Optional[str]) -> list:
    from ..lyapunov.pipeline import families_for

    fams = families_for(family)
    return fams[fams.index(certified_by):] if certified_by in fams else [fams[-1]]


def _with_proof_asked(bracket, rep):
    """The proof at the Delta asked stands for the proven end when the bracket's proves less."""
    from ..lyapunov.bracket import ProvenEnd

    b = bracket
    if rep.proven and (b.proven.delta is None or b.proven.delta < rep.delta):
        b.proven = ProvenEnd(rep.delta, rep.family, f"interval proof at the Delta asked ({rep.family}); "
                                                    f"{b.proven.basis}", list(rep.terms), list(rep.coefficients),
                             rep.proof, b.proven.searches, b.proven.proofs)
    return b


def bracket_reports(controller: str, reports, family: str = "auto", run: Optional[Callable] = None,
                    progress_for: Optional[Callable[[int], Callable]] = None) -> list:
    """The :class:`~exo_verify.lyapunov.bracket.Bracket` of every joint report (in order), also set as
    each report's ``bracket``.

    ``family``: the synthesis's ``--family`` (``auto``: the ladder of
    :data:`~exo_verify.defaults.FAMILY_ORDER` from the family that proved the joint).  ``run(fn, jobs,
    progress)``: how the jobs run (default :func:`exo_verify.parallel.run_jobs`; the synthesis passes
    its own workers' ``JobQueue.map``); ``progress_for(n_jobs)``: the progress callback of the jobs.
    """
    import copy

    from ..lyapunov.bracket import Bracket
    from ..parallel import run_jobs

    keys, unique = [], {}
    for rep in reports:
        gains = {k: float(rep.gains[k]) for k in ("k1", "k2", "k3")}
        known = rep.delta if rep.certified else None
        key = (tuple(gains.values()), rep.family, known, rep.proven)
        keys.append(key)
        unique.setdefault(key, (gains, _ladder(family, rep.family), known, rep.family,
                                rep.delta if rep.proven else None))
    items = list(unique.values())
    jobs = ([("proven", controller, g, lad, known, fam, floor) for g, lad, known, fam, floor in items]
            + [("refuted", controller, g, None, None, None) for g, *_ in items])
    ends = (run or run_jobs)(_end_job, jobs, progress=progress_for and progress_for(len(jobs)))
    n = len(items)
    found = {key: (ends[i], ends[n + i]) for i, key in enumerate(unique)}
    out = []
    for rep, key in zip(reports, keys):
        proven, refuted = found[key]
        b = _with_proof_asked(Bracket(copy.copy(proven), *refuted), rep)
        rep.bracket = b
        out.append(b)
    return out


def bracket_chosen(result, family: str = "auto", executor=None,
                   progress: Optional[Callable[[int, int], None]] = None) -> list:
    """:func:`bracket_reports` of the joints of a :class:`~.gain_search.SynthesisResult` (jobs on
    ``executor``, default a local pool); ``synthesise(..., bracket=True)`` does this on its own workers."""
    from ..parallel import run_jobs

    def run(fn, jobs, progress=None):
        return run_jobs(fn, jobs, executor=executor, progress=progress)

    return bracket_reports(result.controller, result.reports, family, run, progress and (lambda n: progress))


def bracket_on_queue(controller, reports, family, queue, say, bar) -> str:
    """:func:`bracket_reports` on a synthesis's ``queue`` (a :class:`exo_verify.parallel.JobQueue`); the
    note saying so."""
    import time

    t0 = time.perf_counter()
    if queue.running:           # work done ahead is no longer needed: free the workers
        queue.abandon()
    say(f"Delta bracket of the chosen gains of {len(reports)} joint(s): largest Delta proven, smallest refuted")
    bracket_reports(controller, reports, family, queue.map, lambda n: bar("bracket", n))
    return f"Delta bracket of the chosen gains in {time.perf_counter() - t0:.1f} s"


def bracket_table(result) -> list:
    """The Delta bracket of the chosen gains per joint: the lines of ``describe`` (:mod:`.gain_search`)."""
    from ..lyapunov.report import bracket_lines

    lines = ["", "Delta bracket of the chosen gains (how much perturbation they tolerate, rad/s^3):",
             f"{'joint':>5} {'Delta':>8} {'proven':>9} {'family':<6} {'refuted':>9} {'refuted by':<20} "
             f"{'ratio':>6} {'x Delta':>8}"]
    for j, r in zip(result.joints, result.reports):
        b = r.bracket
        if b is None:
            continue
        p = "none" if b.proven.delta is None else f"{b.proven.delta:.4g}"
        q = "none" if b.refuted is None else f"{b.refuted:.4g}"
        ratio = "-" if b.ratio is None else f"{b.ratio:.3g}"
        margin = "-" if b.proven.delta is None else f"{b.proven.delta / r.delta:.3g}"
        lines.append(f"{j:>5} {r.delta:>8.4g} {p:>9} {b.proven.family or '-':<6} {q:>9} {b.refuted_by or '-':<20} "
                     f"{ratio:>6} {margin:>8}")
    for j, r in zip(result.joints, result.reports):
        if r.bracket is not None:
            lines += [f"joint {j}:" + line[1:] if k == 0 else line
                      for k, line in enumerate(bracket_lines(r.bracket, r.delta))]
    lines.append("proven: largest Delta with an interval proof (it holds for every smaller Delta); refuted: "
                 "smallest Delta refuted (k3 by the necessary condition, exact; or a divergence witness, "
                 "simulation evidence); x Delta: the proven end over the Delta the gains were synthesised for")
    return lines


def gains_file_block(brackets) -> dict:
    """The ``bracket`` block of a gains file (:mod:`exo_verify.gains`): per joint, the two ends and
    what refuted the upper one (the evidence is in the certificate beside the file)."""
    return {"proven": [b.proven.delta for b in brackets], "refuted": [b.refuted for b in brackets],
            "refuted_by": [b.refuted_by for b in brackets]}
