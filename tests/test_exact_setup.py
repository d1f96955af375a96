"""The proof's exact set-up in integers (exo_verify/intervals.py ``fraction_interval``,
exo_verify/lyapunov/proof/enclosure.py ``fold``) gives exactly what the plain Fraction arithmetic
it replaced gives: the same floats bit for bit, the same exact coefficients in the same key order.
The references below are that arithmetic, written out."""

import math
import random
from fractions import Fraction

import numpy as np
import pytest

from exo_verify import intervals as iv
from exo_verify.lyapunov.proof.enclosure import Evaluator, fold, sign_combos


def reference_interval(c):
    c = Fraction(c)
    try:
        f = float(c)
    except OverflowError:
        big = float(np.finfo(np.float64).max)
        return (big, np.inf) if c > 0 else (-np.inf, -big)
    exact = Fraction(f)
    if exact == c:
        return f, f
    if exact < c:
        return f, float(np.nextafter(f, np.inf))
    return float(np.nextafter(f, -np.inf)), f


def reference_fold(xpoly, s, t, sigma, scale=Fraction(1), into=None):
    out = {} if into is None else into
    for A, par, ps, c in xpoly:
        sign = 1
        for j in range(3):
            if par[j]:
                sign *= s[j] if A[j] > 0 else t[j]
        if ps:
            sign *= sigma
        out[A] = out.get(A, Fraction(0)) + c * sign * scale
    return out


def _same_floats(a, b):
    return all(x == y and math.copysign(1, x) == math.copysign(1, y) for x, y in zip(a, b))


def test_fraction_interval_matches_the_fraction_arithmetic():
    rng = random.Random(7)
    values = [0, 1, -1, 3, Fraction(1, 3), Fraction(-2, 7), Fraction(10 ** 400, 3), Fraction(-10 ** 400, 7),
              Fraction(1, 10 ** 400), Fraction(-1, 3 * 10 ** 330), 0.1, -2.5, Fraction(2 ** 60 + 1, 2 ** 10)]
    for _ in range(3000):
        n = rng.randint(-10 ** rng.randint(1, 40), 10 ** rng.randint(1, 40))
        d = rng.randint(1, 10 ** rng.randint(1, 40))
        values.append(Fraction(n, d))
        values.append(Fraction(n, 2 ** rng.randint(0, 80)))      # often exact binary floats
    for c in values:
        got, ref = iv.fraction_interval(c), reference_interval(c)
        assert _same_floats(got, ref), (c, got, ref)
        assert got[0] <= Fraction(c) <= got[1] or not all(map(math.isfinite, got))


def _derived(controller, gains):
    from exo_verify.lyapunov import exact_coefficients, search_coefficients
    from exo_verify.lyapunov.proof.field import derive

    fam, res = search_coefficients(controller, "gf6", gains, 1.0, local_starts=0, max_rounds=2)
    coeffs, _, _ = exact_coefficients(controller, "gf6", fam.terms, gains, 1.0, fam, res.w)
    return derive(controller, gains, 1.0, fam.terms, coeffs)


@pytest.mark.parametrize("controller,gains", [("dic", {"k1": 13.004, "k2": 5.501, "k3": 2.0}),
                                              ("3sta", {"k1": 6.0, "k2": 4.0, "k3": 2.0})])
def test_fold_matches_the_fraction_arithmetic_for_every_sign_assignment(controller, gains):
    d = _derived(controller, gains)
    ev = Evaluator(d)
    n = 0
    for s in [(a, b, c) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]:
        for t, sg in sign_combos(s, (True, True, True), ev.zero_sign, d.sw, ev.has_sigma):
            for pm in (1, -1):
                got = fold(d.nominal, s, t, sg)
                fold(d.g, s, t, sg, scale=pm * d.delta, into=got)
                ref = reference_fold(d.nominal, s, t, sg)
                reference_fold(d.g, s, t, sg, scale=pm * d.delta, into=ref)
                assert list(got.items()) == list(ref.items())
                n += 1
            assert list(fold(d.V, s, s, 1).items()) == list(reference_fold(d.V, s, s, 1).items())
    assert n >= 16
