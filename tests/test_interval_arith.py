"""Outward rounding: every interval operation encloses the exact rational result."""

from fractions import Fraction as F

import numpy as np

from exo_verify import intervals as iv


def _exact(a):
    return [F(float(x)) for x in a]


def test_fraction_interval_brackets_exactly():
    for c in (F(1, 3), F(-2, 7), F(10**30 + 1, 3), F(1, 2**60), F(5), F(-1, 10)):
        lo, hi = iv.fraction_interval(c)
        assert F(lo) <= c <= F(hi)
        assert lo == hi or np.nextafter(lo, np.inf) == hi  # tight: adjacent floats
    assert iv.fraction_interval(F(3, 4)) == (0.75, 0.75)   # binary fractions are exact


def test_operations_enclose_exact_results():
    rng = np.random.default_rng(0)
    n = 2000
    a_lo = rng.uniform(-3, 3, n)
    a_hi = a_lo + rng.uniform(0, 2, n)
    b_lo = rng.uniform(-3, 3, n)
    b_hi = b_lo + rng.uniform(0, 2, n)
    s_lo, s_hi = iv.add((a_lo, a_hi), (b_lo, b_hi))
    p_lo, p_hi = iv.mul((a_lo, a_hi), (b_lo, b_hi))
    for i in range(0, n, 7):
        A = (F(a_lo[i]), F(a_hi[i]))
        B = (F(b_lo[i]), F(b_hi[i]))
        assert F(s_lo[i]) <= A[0] + B[0] and A[1] + B[1] <= F(s_hi[i])
        prods = [x * y for x in A for y in B]
        assert F(p_lo[i]) <= min(prods) and max(prods) <= F(p_hi[i])


def test_powers_and_scaling_of_nonnegative_intervals():
    rng = np.random.default_rng(1)
    lo = rng.uniform(0, 1.5, 500)
    hi = lo + rng.uniform(0, 1, 500)
    lo[:10] = 0.0
    pl, ph = iv.powers_nonneg((lo, hi), 7)
    c = iv.fraction_interval(F(-1, 3))
    for k in range(8):
        sl, sh = iv.scale_nonneg(c, (pl[k], ph[k]))
        for i in range(0, 500, 11):
            L, H = F(lo[i]) ** k, F(hi[i]) ** k
            assert F(pl[k][i]) <= L and H <= F(ph[k][i])
            assert pl[k][i] >= 0
            assert F(sl[i]) <= F(-1, 3) * H and F(-1, 3) * L <= F(sh[i])


def test_rounding_is_outward_even_for_exact_sums():
    lo, hi = iv.add((np.array([0.1]), np.array([0.1])), (np.array([0.2]), np.array([0.2])))
    exact = F(0.1) + F(0.2)
    assert F(lo[0]) <= exact <= F(hi[0]) and lo[0] < hi[0]
