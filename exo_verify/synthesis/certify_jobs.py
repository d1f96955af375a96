"""Certification jobs of gain synthesis: one verify_joint per normalised candidate, run in
parallel, and :class:`LazyCertifier`, which certifies candidates only when a choice needs them."""

from __future__ import annotations

import time
from typing import List

import numpy as np

from ..parallel import run_jobs


def level_ok(verdict: str, require: str) -> bool:
    """Does a verdict reach the required level (``proof`` or ``numeric``)?"""
    return verdict == "proven" or (require == "numeric" and verdict == "numerically verified")


def certify_job(controller: str, k1: float, k2: float, k3: float, delta: float, family: str,
                require: str, with_margin: bool) -> dict:
    """One certification (a picklable job): verify_joint at (gains, delta) without paper conditions."""
    from ..lyapunov import verify_joint

    t0 = time.perf_counter()
    rep = verify_joint(controller, {"k1": k1, "k2": k2, "k3": k3}, delta, 1, family,
                       use_proof=(require == "proof"), bisect=with_margin, paper=False, refute_sim=False)
    return {"gains": {"k1": k1, "k2": k2, "k3": k3}, "delta": delta, "verdict": rep.verdict,
            "family": rep.family, "rests_on": rep.rests_on, "largest_delta": rep.largest_delta,
            "ok": level_ok(rep.verdict, require), "seconds": time.perf_counter() - t0,
            "terms": list(rep.terms) if rep.certified else None,
            "coefficients": [float(c) for c in rep.coefficients] if rep.certified else None}


def certify_all(controller, cands, family, require, with_margin, executor, progress):
    jobs = [(controller, c["k1"], c["k2"], c["k3"], 1.0, family, require, with_margin) for c in cands]
    return run_jobs(certify_job, jobs, executor, progress)


class LazyCertifier:
    """Certification results of normalised candidates, computed on demand and kept (shared by joints)."""

    def __init__(self, controller, family, require, executor):
        self.controller, self.family, self.require, self.executor = controller, family, require, executor
        self.done: dict = {}
        self.order: List[dict] = []

    @staticmethod
    def key(g):
        return (g["k1"], g["k2"], g["k3"])

    def certify(self, cands: List[dict]) -> None:
        todo = list({self.key(c): c for c in cands if self.key(c) not in self.done}.values())
        for c, r in zip(todo, certify_all(self.controller, todo, self.family, self.require, False, self.executor, None)):
            self.done[self.key(c)] = r
            self.order.append(r)

    def choose(self, pool: List[dict], vals: np.ndarray, joints) -> dict:
        """Per joint, the index in ``pool`` of the certified candidate with the smallest objective
        (ties: the first in ``pool``), or None.  Candidates are certified in increasing order of each
        joint's objective until one certifies, so no candidate is certified that could not be chosen."""
        order = {j: sorted(range(len(pool)), key=lambda i: (vals[i, j - 1], i)) for j in joints}
        pos, choice = {j: 0 for j in joints}, {}
        while len(choice) < len(joints):
            need = []
            for j in joints:
                if j in choice:
                    continue
                while pos[j] < len(pool) and self.key(pool[order[j][pos[j]]]) in self.done:
                    i = order[j][pos[j]]
                    if self.done[self.key(pool[i])]["ok"]:
                        choice[j] = i
                        break
                    pos[j] += 1
                if j in choice:
                    continue
                if pos[j] >= len(pool):
                    choice[j] = None
                else:
                    need.append(pool[order[j][pos[j]]])
            if need:
                self.certify(self.fill(need, pool, order, pos, choice))
        return choice

    def fill(self, need, pool, order, pos, choice) -> list:
        """``need`` topped up, while workers would idle, with the next unknown candidates of the joints
        still open (round robin): speculative work that changes no choice, only when it is done."""
        from ..parallel import default_workers

        keys = {self.key(c) for c in need}
        nxt = {j: pos[j] + 1 for j in order if j not in choice}
        while len(keys) < default_workers() and any(nxt[j] < len(pool) for j in nxt):
            for j in sorted(nxt):
                while nxt[j] < len(pool) and (self.key(pool[order[j][nxt[j]]]) in self.done
                                              or self.key(pool[order[j][nxt[j]]]) in keys):
                    nxt[j] += 1
                if nxt[j] < len(pool) and len(keys) < default_workers():
                    need.append(pool[order[j][nxt[j]]])
                    keys.add(self.key(pool[order[j][nxt[j]]]))
        return need


