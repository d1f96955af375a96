"""The natural interval extension of :class:`~.enclosure.IntervalPoly` as compiled C.

``natural_kernel.c`` performs the same IEEE-754 operations in the same order as the numpy
path of :meth:`IntervalPoly.natural` (every + and * rounded to nearest, ends moved outward by
``nextafter``), one box at a time instead of one numpy call per monomial and operation, so
the ends are bit-identical (tested) and a proof's boxes, tree and verdict do not depend on
which path ran.  ``exo_enclose`` (:func:`enclose`) does a whole :meth:`IntervalPoly.enclose` in
one call: the natural extension, the mean-value form about the box centre with the natural
extensions of the three derivatives, their intersection, again in the numpy path's order (tested
bit for bit against :meth:`IntervalPoly.enclose_numpy`).  It is built once per machine with
``gcc -O2 -ffp-contract=off`` into the compile cache (:mod:`exo_verify.compile_cache`).

Which path runs is a strategy of :data:`INTERVAL_KERNELS`, named by the ``interval_kernel`` keyword
of :func:`.branch_and_bound.prove`, :class:`.enclosure.Evaluator` and the :class:`.enclosure.IntervalPoly`
methods (default ``defaults.INTERVAL_KERNEL``, "compiled"; ``EXO_VERIFY_NUMPY_INTERVALS=1`` makes
"numpy" the default): :func:`kernel` returns the compiled function, or None for "numpy" and when gcc
is missing or the build fails, and the numpy path then runs.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from ...defaults import choose
from ...errors import InputError

SOURCE = Path(__file__).with_name("natural_kernel.c")
FLAGS = ("-O2", "-ffp-contract=off", "-fno-fast-math", "-std=c99")
MAXPOW = 64
_STATE: dict = {}


def _build():
    from ...compile_cache import cached_library

    dll = ctypes.CDLL(str(cached_library(SOURCE, "natural_kernel", FLAGS)))
    fn = dll.exo_natural
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p,
                   ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    enc = dll.exo_enclose
    enc.restype = ctypes.c_int
    enc.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 11
    _STATE["enclose"] = enc
    bnd = dll.exo_bounds
    bnd.restype = ctypes.c_int
    bnd.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long] + \
        [ctypes.c_void_p] * 13
    _STATE["bounds"] = bnd
    return fn


def _compiled():
    """The compiled ``exo_natural``, built once per process, or None when the build fails."""
    if "fn" not in _STATE:
        try:
            _STATE["fn"] = _build()
        except (OSError, RuntimeError):
            _STATE["fn"] = None
    return _STATE["fn"]


def _numpy():
    return None


#: The interval kernels by name: a function returning the compiled ``exo_natural``, or None for the
#: numpy path (the default: ``defaults.INTERVAL_KERNEL``).
INTERVAL_KERNELS = {"compiled": _compiled, "numpy": _numpy}


def check_kernel(name: str | None) -> None:
    """Refuse (InputError naming the choices) an ``interval_kernel`` that is not None or a name of
    :data:`INTERVAL_KERNELS`."""
    if name is not None and (not isinstance(name, str) or name not in INTERVAL_KERNELS):
        raise InputError(f"unknown interval kernel {name!r}; choose from {', '.join(INTERVAL_KERNELS)}")


def kernel(name: str | None = None):
    """The compiled ``exo_natural`` (a ctypes function) for the interval kernel ``name`` (None: the
    default, ``defaults.strategy_default``), or None when the numpy path must run."""
    return choose("interval_kernel", INTERVAL_KERNELS, name, "interval kernel")()


class PackedPoly:
    """Exponents and coefficient intervals of one polynomial as C arrays."""

    def __init__(self, A, c, maxpow):
        self.t = len(A)
        self.A = np.ascontiguousarray(np.array(A, dtype=np.intc).reshape(-1, 3))
        self.clo = np.ascontiguousarray([a for a, _ in c], dtype=np.float64)
        self.chi = np.ascontiguousarray([b for _, b in c], dtype=np.float64)
        self.maxpow = np.ascontiguousarray(maxpow, dtype=np.intc)
        self.fits = max(maxpow, default=0) <= MAXPOW
        # the arrays' addresses, read once (each ``.ctypes`` access builds an object; the arrays stay
        # alive as attributes, so the addresses stay valid)
        self.ptrs = (self.A.ctypes.data, self.clo.ctypes.data, self.chi.ctypes.data, self.maxpow.ctypes.data)


class PackedEnclosure:
    """A polynomial and its three derivatives packed for ``exo_enclose`` (see :func:`enclose`)."""

    def __init__(self, polys):
        self.polys = polys                     # PackedPoly of the polynomial, then of d/du1, d/du2, d/du3
        self.fits = all(p.fits for p in polys)
        self.ts = np.array([p.t for p in polys], dtype=np.int64)
        self.ptrs = [np.array([p.ptrs[i] for p in polys], dtype=np.uintp) for i in range(4)]
        # the addresses of these arrays, read once (as PackedPoly.ptrs)
        self.addrs = (self.ts.ctypes.data,) + tuple(a.ctypes.data for a in self.ptrs)


#: the 8 possible ``use`` flag arrays of :func:`enclose` and their addresses, built once
_FLAGS = {}


def _flags(use):
    key = np.asarray(use, dtype=np.bool_).tobytes()
    hit = _FLAGS.get(key)
    if hit is None:
        arr = np.frombuffer(key, dtype=np.bool_).astype(np.intc)
        hit = _FLAGS[key] = (arr, arr.ctypes.data)
    return hit[1]


def enclose(packed: PackedEnclosure, lo, hi, use, smear=None):
    """Ends (lo, hi) of IntervalPoly.enclose on boxes lo, hi (N x 3) by the compiled kernel; ``use``
    (3 ints): whether the derivative in u_j enters the mean-value form; ``smear``: None, or a
    C-contiguous float64 (N, 3) array updated in place (see :meth:`IntervalPoly.enclose`)."""
    fn = _STATE.get("enclose")
    lo = np.ascontiguousarray(lo, dtype=np.float64)
    hi = np.ascontiguousarray(hi, dtype=np.float64)
    n = lo.shape[0]
    out = np.empty((2, n))
    base = out.ctypes.data
    ts, A, clo, chi, mp = packed.addrs
    rc = fn(n, lo.ctypes.data, hi.ctypes.data, ts, A, clo, chi, mp, _flags(use), base, base + 8 * n,
            None if smear is None else smear.ctypes.data)
    if rc != 0:
        raise RuntimeError("natural_kernel: exponent above its limit")
    return out[0], out[1]


def natural(fn, packed: PackedPoly, lo, hi):
    """Ends (lo, hi) of the natural extension on boxes lo, hi (N x 3) by the compiled kernel."""
    lo = np.ascontiguousarray(lo, dtype=np.float64)
    hi = np.ascontiguousarray(hi, dtype=np.float64)
    n = lo.shape[0]
    out = np.empty((2, n))
    a, clo, chi, mp = packed.ptrs
    base = out.ctypes.data
    rc = fn(n, lo.ctypes.data, hi.ctypes.data, packed.t, a, clo, chi, mp, base, base + 8 * n)
    out_lo, out_hi = out[0], out[1]
    if rc != 0:
        raise RuntimeError("natural_kernel: exponent above its limit")
    return out_lo, out_hi


class BoundsTable:
    """The packed polynomials one :class:`~.enclosure.Evaluator` has handed to ``exo_bounds``
    (:func:`bounds`), as the flat arrays of addresses the kernel reads."""

    def __init__(self):
        self.packed, self.has = [], []
        self._arrays = None

    def add(self, packed: PackedEnclosure, has_deriv) -> int:
        """Index of a polynomial (with its derivatives) in the table."""
        self.packed.append(packed)
        self.has.extend(int(bool(h)) for h in has_deriv)
        self._arrays = None
        return len(self.packed) - 1

    def arrays(self):
        if self._arrays is None:
            ts = np.ascontiguousarray(np.concatenate([p.ts for p in self.packed]), dtype=np.int64)
            ptrs = [np.ascontiguousarray(np.concatenate([p.ptrs[i] for p in self.packed]), dtype=np.uintp)
                    for i in range(4)]
            has = np.ascontiguousarray(self.has, dtype=np.intc)
            keep = (ts, *ptrs, has)
            self._arrays = (keep, tuple(a.ctypes.data for a in keep))
        return self._arrays[1]


def bounds(table: BoundsTable, lo, hi, grp, first, count, members, smear=None):
    """(lower end of V, upper end of the worst W) on boxes lo, hi (N x 3) by ``exo_bounds`` in one
    call: box i is in group ``grp[i]``, whose polynomials are ``members[first[g]:first[g] +
    count[g]]`` (indices of ``table``, V first); ``smear``: None or a zeroed C-contiguous (N, 3)
    float64 array updated as by :meth:`~.enclosure.IntervalPoly.enclose`."""
    fn = _STATE.get("bounds")
    lo = np.ascontiguousarray(lo, dtype=np.float64)
    hi = np.ascontiguousarray(hi, dtype=np.float64)
    grp = np.ascontiguousarray(grp, dtype=np.int64)
    first = np.ascontiguousarray(first, dtype=np.int64)
    count = np.ascontiguousarray(count, dtype=np.int64)
    members = np.ascontiguousarray(members, dtype=np.int64)
    n, n_groups = lo.shape[0], first.shape[0]
    out = np.empty((2, n))
    work = np.empty(3 * n_groups, dtype=np.intc)
    base = out.ctypes.data
    rc = fn(n, lo.ctypes.data, hi.ctypes.data, grp.ctypes.data, n_groups, first.ctypes.data, count.ctypes.data,
            members.ctypes.data, *table.arrays(), work.ctypes.data, base, base + 8 * n,
            None if smear is None else smear.ctypes.data)
    if rc != 0:
        raise RuntimeError("natural_kernel: exponent above its limit")
    return out[0], out[1]
