"""The two interval cores as ``exo-verify selftest`` drives them (see :mod:`.selftest`).

:data:`FLOAT_FUNCTIONS` and :data:`EXACT_FUNCTIONS` map an ITF1788 operation to the functions of
:mod:`exo_verify.intervals` and :mod:`exo_verify.lyapunov.independent.exact_intervals` that compute
it, each with an evaluator ``(xs, k) -> (lo, hi)``: ``xs`` the argument intervals (float pairs
for the float64 core, exact intervals made by ``exact_intervals.interval`` for the exact core),
``k`` the integer exponent of ``pown`` (else None).  Functions are looked up on their module at
call time, so a patched module is what is tested.  An evaluator raises :class:`Skip` for inputs
outside the function's stated domain; an upper-bound-only function returns ``lo = None``.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from .. import intervals as iv
from .independent import exact_intervals as ex
from .itl import Vector, float_down, float_up


class Skip(Exception):
    """A vector outside a function's domain; ``str(exc)`` is the reason."""


# --- the float64 core ---------------------------------------------------------------------------

def _a(x: tuple[float, float]):
    return np.array([x[0]]), np.array([x[1]])


def _nonneg(*xs):
    if any(x[0] < 0 for x in xs):
        raise Skip("input not in [0, inf)")


def _symmetric(x):
    if not (x[0] == -x[1] and x[1] >= 0):
        raise Skip("second argument not of the form [-h, h]")


def _f_unary(name):
    return lambda xs, k: getattr(iv, name)(_a(xs[0]))


def _f_binary(name):
    return lambda xs, k: getattr(iv, name)(_a(xs[0]), _a(xs[1]))


def _f_nonneg(name):
    def run(xs, k):
        _nonneg(*xs)
        return getattr(iv, name)(_a(xs[0]), _a(xs[1]))
    return run


def _f_upper(name):
    """An upper-bound function of magnitudes (x <= a, y <= b): only the hi end is checked."""
    def run(xs, k):
        _nonneg(*xs)
        return None, getattr(iv, name)(np.array([xs[0][1]]), np.array([xs[1][1]]))
    return run


def _f_scale_nonneg(xs, k):
    _nonneg(xs[1])
    return iv.scale_nonneg((float(xs[0][0]), float(xs[0][1])), _a(xs[1]))


def _f_widen(xs, k):
    _symmetric(xs[1])
    return iv.widen(_a(xs[0]), np.array([xs[1][1]]))


def _f_powers_nonneg(xs, k):
    _nonneg(xs[0])
    if k < 0:
        raise Skip("negative exponent")
    lo, hi = iv.powers_nonneg(_a(xs[0]), k)
    return lo[k], hi[k]


#: ITF1788 operation -> (function of exo_verify.intervals, evaluator)
FLOAT_FUNCTIONS = {
    "add": [("add", _f_binary("add")), ("add_cheap", _f_binary("add_cheap")), ("widen", _f_widen),
            ("add_up_nonneg", _f_upper("add_up_nonneg"))],
    "sub": [("sub", _f_binary("sub"))],
    "neg": [("neg", _f_unary("neg"))],
    "mul": [("mul", _f_binary("mul")), ("mul_cheap", _f_binary("mul_cheap")), ("mul_nonneg", _f_nonneg("mul_nonneg")),
            ("scale_nonneg", _f_scale_nonneg), ("mul_up_nonneg", _f_upper("mul_up_nonneg"))],
    "div": [("div", _f_binary("div"))],
    "sqr": [("sqr", _f_unary("sqr"))],
    "pown": [("pown", lambda xs, k: iv.pown(_a(xs[0]), k)), ("powers_nonneg", _f_powers_nonneg)],
    "sqrt": [("sqrt", _f_unary("sqrt"))],
    "abs": [("fabs", _f_unary("fabs"))],
    "min": [("fmin", _f_binary("fmin"))],
    "max": [("fmax", _f_binary("fmax"))],
}

#: argument pattern of each operation: I an interval, N an integer
SIGNATURES = {"add": "II", "sub": "II", "mul": "II", "div": "II", "min": "II", "max": "II",
              "neg": "I", "sqr": "I", "sqrt": "I", "abs": "I", "pown": "IN"}


def _scalar(x) -> float:
    return float(np.asarray(x, dtype=np.float64).reshape(-1)[0])


def float_outcome(evaluate, xs, k, tight):
    """(passed, tight, result floats, has a NaN end) of one float64-core run."""
    lo, hi = evaluate(xs, k)
    lo = None if lo is None else _scalar(lo)
    hi = _scalar(hi)
    nan = (lo is not None and math.isnan(lo)) or math.isnan(hi)
    if tight is None:  # TIGHT is empty: contained in every result
        return True, False, (lo, hi), nan
    rlo = -math.inf if lo is None or math.isnan(lo) else lo
    rhi = math.inf if math.isnan(hi) else hi
    ok = rlo <= tight[0] and rhi >= tight[1]
    return ok, ok and lo is not None and (lo, hi) == tight, (lo, hi), nan


# --- the exact core -----------------------------------------------------------------------------

def _number_types():
    types = [("Fraction", lambda q: q)]
    try:
        from flint import fmpq
    except ImportError:  # pragma: no cover -- python-flint is a dependency
        return types
    return types + [("fmpq", lambda q: fmpq(q.numerator, q.denominator))]


def _as_fraction(x) -> Fraction:
    if isinstance(x, (Fraction, int)):
        return Fraction(x)
    return Fraction(int(x.p), int(x.q))  # flint.fmpq


def _e_pown(xs, k):
    if k < 0:
        raise Skip("negative exponent")
    return ex.pown(xs[0], k)


def _e_symmetric_mul(xs, k):
    _symmetric(xs[1])
    return ex.symmetric_mul(xs[0], xs[1][1])


EXACT_FUNCTIONS = {
    "add": [("add", lambda xs, k: ex.add(xs[0], xs[1]))],
    "sub": [("sub", lambda xs, k: ex.sub(xs[0], xs[1]))],
    "neg": [("neg", lambda xs, k: ex.neg(xs[0]))],
    "mul": [("mul", lambda xs, k: ex.mul(xs[0], xs[1])), ("symmetric_mul", _e_symmetric_mul)],
    "sqr": [("sqr", lambda xs, k: ex.sqr(xs[0]))],
    "pown": [("pown", _e_pown)],
}


def exact_outcome(evaluate, xs, k, tight):
    """(passed, tight, result floats, note) of one exact-core run, with every number type."""
    for type_name, make in _number_types():
        args = [ex.interval(make(ex.exact(lo)), make(ex.exact(hi))) for lo, hi in xs]
        lo, hi = evaluate(args, k)
        lo, hi = _as_fraction(lo), _as_fraction(hi)
        result = (float_down(lo), float_up(hi))
        if lo > hi:
            return False, False, result, f"lo > hi with {type_name} ends"
        if tight is not None and not (result[0] <= tight[0] and result[1] >= tight[1]):
            return False, False, result, f"with {type_name} ends"
    return True, tight is not None and result == tight, result, ""


# --- the arguments of a vector ------------------------------------------------------------------

def vector_arguments(vec: Vector, exact: bool):
    """(interval floats, exponent, unbounded input) of a vector, or Skip."""
    if vec.decorated:
        raise Skip("decorated")
    sig = SIGNATURES[vec.op]
    if len(vec.args) != len(sig) or len(vec.results) != 1 or vec.results[0].kind != "interval":
        raise Skip("unsupported arguments or result")
    xs, k = [], None
    for s, v in zip(sig, vec.args):
        if s == "I":
            if v.kind != "interval":
                raise Skip("unsupported arguments or result")
            if v.empty:
                raise Skip("empty input")
            xs.append(v.floats())
            if exact and not all(map(math.isfinite, xs[-1])):  # also a literal beyond +-MAX
                raise Skip("unbounded input")
        elif v.kind != "number" or not isinstance(v.lo, Fraction) or v.lo.denominator != 1:
            raise Skip("non-integer exponent")
        else:
            k = int(v.lo)
    unbounded = any(math.isinf(e) for x in xs for e in x)
    return xs, k, unbounded
