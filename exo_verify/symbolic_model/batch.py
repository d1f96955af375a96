"""Evaluate a model Function on large batches of states at C speed.

Calling a CasADi Function from Python costs tens of microseconds, and converting NumPy
arrays to CasADi matrices costs almost a microsecond per state.  :class:`BatchFunction`
compiles ``f.map(chunk)`` to C once (cached, see :mod:`exo_verify.compile_cache`) and calls the compiled
code through ``ctypes`` directly on the NumPy buffers, in chunks spread over threads
(``ctypes`` releases the GIL during the call).

    from exo_verify.symbolic_model.batch import BatchFunction
    fd = BatchFunction(model.forward_dynamics)
    ddq = fd(q, dq, tau)          # q, dq, tau: arrays (N, n); result (N, n)
"""

from __future__ import annotations

import ctypes
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Optional

import casadi as ca
import numpy as np

from ..compile_cache import compile_library

_DBL_P = ctypes.POINTER(ctypes.c_double)


class BatchFunction:
    """A compiled, mapped version of a single-output-per-state casadi.Function.

    Parameters
    ----------
    f : casadi.Function
        Dense vector inputs and outputs (column vectors or matrices, evaluated per state).
    chunk : int
        States per compiled call.
    threads : int
        Worker threads (default: the number of cores, at most 8).
    """

    def __init__(self, f: ca.Function, chunk: int = 4096, threads: Optional[int] = None,
                 cache: Optional[Path] = None):
        self.f = f
        self.chunk = int(chunk)
        self.threads = threads or min(8, os.cpu_count() or 1)
        mapped = f.map(f"{f.name()}_map{self.chunk}", "serial", self.chunk, [], [])
        self._lib_path = compile_library([mapped], f"batch_{f.name()}", cache=cache)
        self._lib = ctypes.CDLL(str(self._lib_path))
        self._fn = getattr(self._lib, mapped.name())
        self._fn.restype = ctypes.c_int
        self._sizes = (mapped.sz_arg(), mapped.sz_res(), mapped.sz_iw(), mapped.sz_w())
        self._n_in = [f.numel_in(i) for i in range(f.n_in())]
        self._n_out = [f.numel_out(i) for i in range(f.n_out())]

    def _call_chunk(self, ins, outs) -> None:
        sz_arg, sz_res, sz_iw, sz_w = self._sizes
        arg = (_DBL_P * max(1, sz_arg))(*[a.ctypes.data_as(_DBL_P) for a in ins])
        res = (_DBL_P * max(1, sz_res))(*[r.ctypes.data_as(_DBL_P) for r in outs])
        iw = (ctypes.c_longlong * max(1, sz_iw))()
        w = (ctypes.c_double * max(1, sz_w))()
        if self._fn(arg, res, iw, w, 0) != 0:
            raise RuntimeError(f"compiled {self.f.name()} failed")

    def __call__(self, *arrays):
        """Evaluate on N states: inputs of shape (N, numel_in), outputs (N, numel_out)."""
        if len(arrays) != len(self._n_in):
            raise ValueError(f"{self.f.name()} takes {len(self._n_in)} inputs")
        N = arrays[0].shape[0]
        ins = [np.ascontiguousarray(np.asarray(a, dtype=float).reshape(N, k)) for a, k in zip(arrays, self._n_in)]
        starts = list(range(0, N, self.chunk))
        outs = [np.empty((len(starts) * self.chunk, k)) for k in self._n_out]

        def work(s):
            e = min(s + self.chunk, N)
            if e - s == self.chunk:
                chunk_in = [a[s:e] for a in ins]
            else:  # pad the last chunk
                chunk_in = [np.vstack([a[s:e], np.repeat(a[e - 1:e], self.chunk - (e - s), 0)]) for a in ins]
            self._call_chunk(chunk_in, [o[s:s + self.chunk] for o in outs])

        if self.threads > 1 and len(starts) > 1:
            with ThreadPoolExecutor(self.threads) as pool:
                list(pool.map(work, starts))
        else:
            for s in starts:
                work(s)
        res = [o[:N] for o in outs]
        return res[0] if len(res) == 1 else res
