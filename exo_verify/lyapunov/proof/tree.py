"""The bisection tree of a branch and bound, recorded so that a checker can replay the proof."""

from __future__ import annotations

import numpy as np


class SplitTree:
    """The bisection tree of a branch and bound: which node was halved along which coordinate.

    Nodes 0..n_roots-1 are the initial boxes; :meth:`split` gives the children of a batch of nodes
    (lower halves first, then upper halves).  :meth:`encode` writes each root's subtree in pre-order
    as a string: ``"0"``, ``"1"`` or ``"2"`` for a node halved along that coordinate (followed by
    its lower then its upper half), ``"L"`` for a leaf (a box the proof decided).
    """

    def __init__(self, n_roots: int):
        self.n_roots, self.next_id = n_roots, n_roots
        self.parents, self.dims, self.firsts = [], [], []

    def split(self, ids, dims):
        n = ids.shape[0]
        first = self.next_id
        self.next_id += 2 * n
        self.parents.append(ids)
        self.dims.append(dims)
        self.firsts.append(first)
        return np.arange(first, first + 2 * n)

    def encode(self) -> list:
        total = self.next_id
        dim = np.full(total, -1, dtype=np.int64)
        lower = np.full(total, -1, dtype=np.int64)
        upper = np.full(total, -1, dtype=np.int64)
        for ids, dims, first in zip(self.parents, self.dims, self.firsts):
            n = ids.shape[0]
            dim[ids] = dims
            lower[ids] = np.arange(first, first + n)
            upper[ids] = np.arange(first + n, first + 2 * n)
        dim, lower, upper = dim.tolist(), lower.tolist(), upper.tolist()
        out = []
        for root in range(self.n_roots):
            chars, todo = [], [root]
            while todo:
                node = todo.pop()
                d = dim[node]
                if d < 0:
                    chars.append("L")
                else:
                    chars.append("012"[d])
                    todo.append(upper[node])
                    todo.append(lower[node])
            out.append("".join(chars))
        return out
