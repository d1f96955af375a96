"""Certification jobs of gain synthesis: one job per normalised candidate (:func:`certify_job`), and
:class:`LazyCertifier`, which certifies candidates only when a choice needs them."""

from __future__ import annotations

import time
from typing import Callable, List, Optional

import numpy as np

from .point_verdict import map_job, point_strategy


def level_ok(verdict: str, require: str) -> bool:
    """Does a verdict reach the required level (``proof`` or ``numeric``)?"""
    return verdict == "proven" or (require == "numeric" and verdict == "numerically verified")


def certify_job(controller: str, k1: float, k2: float, k3: float, delta: float, family: str,
                require: str, with_margin: bool, strategy: Optional[str] = None) -> dict:
    """One certification (a picklable job).

    For a proof without the largest Delta: the certified-region map's per-point procedure
    (:func:`.point_verdict.map_job`: the fast search straight to the interval proof, family by
    family, ``verify_joint`` on one family for what that leaves open), which proves every candidate
    that ``verify_joint`` proves, at about half its cost.  Otherwise (``require`` numeric, or
    ``with_margin``: the largest Delta too), and for a ``strategy`` whose certifier is
    "verify_joint" (the benchmarks' baseline, "unstaged"): ``verify_joint`` at (gains, delta) without
    paper conditions."""
    from ..lyapunov import verify_joint

    t0 = time.perf_counter()
    st = point_strategy(strategy)
    if require == "proof" and not with_margin and st.certifier == "map":
        return _point_certification(controller, k1, k2, k3, delta, family, t0, st.name)
    rep = verify_joint(controller, {"k1": k1, "k2": k2, "k3": k3}, delta, 1, family,
                       use_proof=(require == "proof"), bisect=with_margin, paper=False, refute_sim=False)
    return {"gains": {"k1": k1, "k2": k2, "k3": k3}, "delta": delta, "verdict": rep.verdict,
            "family": rep.family, "rests_on": rep.rests_on, "largest_delta": rep.largest_delta,
            "ok": level_ok(rep.verdict, require), "seconds": time.perf_counter() - t0,
            "terms": list(rep.terms) if rep.certified else None,
            "coefficients": [float(c) for c in rep.coefficients] if rep.certified else None}


def _point_certification(controller, k1, k2, k3, delta, family, t0, strategy) -> dict:
    from ..lyapunov import families_for

    families = tuple(families_for(family))
    r = map_job(controller, k1, k2, k3, delta, families, True, False, strategy=strategy)
    ok = r["verdict"] == "proven"
    tried = ", ".join(families)
    rests_on = (f"interval proof over {r['boxes']} boxes, exact rational coefficients ({r['family']})" if ok
                else f"no interval proof in families {tried} (the certified-region map's per-point procedure)")
    return {"gains": {"k1": k1, "k2": k2, "k3": k3}, "delta": delta, "verdict": r["verdict"],
            "family": r["family"], "rests_on": rests_on, "largest_delta": None, "ok": ok,
            "seconds": time.perf_counter() - t0, "terms": list(r["terms"]) if ok else None,
            "coefficients": [float(c) for c in r["coefficients"]] if ok else None}


def certify_all(controller, cands, family, require, with_margin, queue, progress, strategy: Optional[str] = None):
    """:func:`certify_job` of every candidate at Delta = 1 on ``queue`` (a :class:`~exo_verify.parallel.JobQueue`),
    with the point strategy named ``strategy`` (None: the default, resolved here, not in the workers)."""
    name = point_strategy(strategy).name
    jobs = [(controller, c["k1"], c["k2"], c["k3"], 1.0, family, require, with_margin, name) for c in cands]
    return queue.map(certify_job, jobs, progress)


class LazyCertifier:
    """Certification results of normalised candidates, computed on demand and kept (shared by joints).

    ``queue`` (:class:`exo_verify.parallel.JobQueue`) runs the jobs.  A joint's next candidate is
    submitted as soon as a worker is free; a worker that would otherwise idle works ahead (see
    :meth:`choose`).  What is done ahead depends on how fast the jobs run, but no choice does, and
    neither does :meth:`needed`, the record of the search.
    """

    def __init__(self, controller, family, require, queue, strategy: Optional[str] = None):
        self.controller, self.family, self.require, self.queue = controller, family, require, queue
        self.strategy = point_strategy(strategy).name   # resolved here: the jobs carry the name
        self.done: dict = {}          # candidate key -> certification result
        self.finals: dict = {}        # key of a final job -> its result
        self.running: set = set()     # keys of the jobs submitted and not yet back
        self._final_keys: set = set()

    @staticmethod
    def key(g):
        return (g["k1"], g["k2"], g["k3"])

    def _job(self, c):
        return (self.key(c), certify_job, (self.controller, c["k1"], c["k2"], c["k3"], 1.0, self.family,
                                           self.require, False, self.strategy))

    def _scan(self, pool, order, joints):
        """(choice, open): each joint's choice where its candidates are known far enough, and per
        joint still open its order from the first candidate not yet known on."""
        choice, open_ = {}, {}
        for j in joints:
            for p, i in enumerate(order[j]):
                r = self.done.get(self.key(pool[i]))
                if r is None:
                    open_[j] = order[j][p:]
                    break
                if r["ok"]:
                    choice[j] = i
                    break
            else:
                choice[j] = None
        return choice, open_

    def choose(self, pool: List[dict], vals: np.ndarray, joints, ahead: Optional[Callable] = None,
               final: Optional[Callable] = None) -> dict:
        """Per joint, the index in ``pool`` of the certified candidate with the smallest objective
        (ties: the first in ``pool``), or None.  Candidates are certified in increasing order of each
        joint's objective until one certifies; a candidate that could not be chosen is certified
        only ahead of time, by a worker that had nothing else to do.

        ``ahead(candidate)``: [(candidate, objective values (n_joints,))] that a later round will add
        to the pool if ``candidate`` is chosen (the refinement's neighbours); free workers certify
        those that would then come before it in a joint's order, then the candidates after it.
        ``final(joint, index)``: the job (key, fn, args) to run once ``joint`` has chosen
        ``pool[index]`` (its results are kept in :attr:`finals`); free workers run it as soon as the
        choice is known, or ahead for the best candidate certified so far, and do nothing else ahead.
        """
        order = _orders(pool, vals, joints)
        while True:
            choice, open_ = self._scan(pool, order, joints)
            if not open_:
                return choice
            for key, fn, args in self._wanted(pool, vals, choice, open_, ahead, final):
                if self.queue.running >= self.queue.capacity:
                    break
                if key not in self.done and key not in self.finals:
                    self._start(key, fn, args)
            self.collect()

    def _start(self, key, fn, args) -> None:
        """Submit the job unless it is already running."""
        if key not in self.running:
            self.running.add(key)
            self.queue.submit(key, fn, *args)

    def collect(self) -> None:
        """Wait for the next job and keep its result."""
        key, r = self.queue.next_result()
        self.running.discard(key)
        if key in self._final_keys:
            self.finals[key] = r
        else:
            self.done[key] = r

    def _wanted(self, pool, vals, choice, open_: dict, ahead, final):
        """Jobs in the order they are wanted: every open joint's next candidate; then the final jobs
        of the joints that have chosen and, per open joint, the final job of the first candidate
        certified after its next one; without ``final``, round robin over the open joints, (with
        ``ahead``) the neighbours of its next candidate that would come before it in the joint's
        order, then the candidates after it.  (A job that runs long is usually a proof that will
        succeed, and failures are quick, so the neighbours come first.)"""
        for j in sorted(open_):
            yield self._job(pool[open_[j][0]])
        if final is not None:
            yield from self._finals(pool, choice, open_, final)
            return
        later = {}
        for j in sorted(open_):
            f, nxt = open_[j][0], [pool[i] for i in open_[j][1:]]
            near = [] if ahead is None else [c for _, _, c in sorted(
                (row[j - 1], n, c) for n, (c, row) in enumerate(ahead(pool[f])) if row[j - 1] < vals[f, j - 1])]
            later[j] = near + nxt
        for p in range(max(len(v) for v in later.values())):
            for j in sorted(later):
                if p < len(later[j]):
                    yield self._job(later[j][p])

    def _finals(self, pool, choice, open_, final):
        for j in sorted(choice):
            if choice[j] is not None:
                yield self._final(final, j, choice[j])
        for j in sorted(open_):
            best = next((i for i in open_[j][1:] if (self.done.get(self.key(pool[i])) or {}).get("ok")), None)
            if best is not None:
                yield self._final(final, j, best)

    def _final(self, final, j, i):
        key, fn, args = final(j, i)
        self._final_keys.add(key)
        return key, fn, args

    def run_finals(self, fn: Callable, jobs: dict) -> dict:
        """The results of the final jobs ``jobs`` (key -> args of ``fn``), those already done or running
        ahead included.  When none of them is running, the jobs still running (started ahead and no
        longer needed) are abandoned first, so that they do not hold workers."""
        if not any(k in self.running for k in jobs):
            self.queue.abandon()
            self.running.clear()
        self._final_keys.update(jobs)
        for k, args in jobs.items():
            if k not in self.finals:
                self._start(k, fn, args)
        while any(k not in self.finals for k in jobs):
            self.collect()
        return {k: self.finals[k] for k in jobs}

    def needed(self, pool: List[dict], vals: np.ndarray, joints, choice: dict) -> List[dict]:
        """The results the choice rests on, in pool order: for each joint, every candidate up to and
        including its choice in its order (all of them when it has none)."""
        used = set()
        for j, order in _orders(pool, vals, joints).items():
            used.update(order if choice[j] is None else order[:order.index(choice[j]) + 1])
        return [self.done[self.key(pool[i])] for i in sorted(used)]


def _orders(pool, vals, joints) -> dict:
    """Per joint, the pool's indices by increasing objective (ties: first in the pool)."""
    return {j: sorted(range(len(pool)), key=lambda i: (vals[i, j - 1], i)) for j in joints}
