"""The fast paths give bit for bit what the reference paths give.

* the compiled natural interval extension and the compiled enclosure (``proof/natural_c.py``)
  against the numpy ones, on random polynomials and boxes (zeros, huge values, overflow) and
  through a whole proof;
* the LP handed to Clarabel directly (``search/lp.py`` ``conic_data``) against the problem
  cvxpy builds (``get_problem_data``), and its solution against cvxpy's;
* the chunked, buffered evaluation of the term rates against a plain CasADi call.
"""

from fractions import Fraction

import numpy as np
import pytest

from exo_verify.lyapunov.proof import natural_c, prove
from exo_verify.lyapunov.proof.enclosure import IntervalPoly
from exo_verify.lyapunov.search import lp
from exo_verify.lyapunov.search.family import evaluate_rates, prepare_family
from exo_verify.lyapunov.search.sampling import cube_grid

KERNEL_BUILT = natural_c.kernel("compiled") is not None
needs_kernel = pytest.mark.skipif(not KERNEL_BUILT, reason="compiled interval kernel unavailable (no gcc)")


def _same(a, b):
    return np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b))


def _random_case(rng):
    """A random polynomial with rational coefficients and boxes (zeros, tiny and huge ends)."""
    coeffs = {tuple(int(a) for a in rng.integers(0, 9, 3)):
              Fraction(int(rng.integers(-10**6, 10**6)), int(rng.integers(1, 10**5)))
              for _ in range(int(rng.integers(1, 40)))}
    n = int(rng.integers(1, 40))
    lo = np.abs(rng.standard_normal((n, 3))) * rng.choice([1e-300, 1e-3, 1.0, 1e3, 1e150])
    lo[rng.random((n, 3)) < 0.2] = 0.0
    hi = lo + np.abs(rng.standard_normal((n, 3))) * rng.choice([0.0, 1e-6, 1.0, 1e100])
    return IntervalPoly(coeffs), lo, hi


@needs_kernel
def test_compiled_natural_extension_is_bit_identical():
    rng = np.random.default_rng(7)
    import warnings
    for _ in range(200):
        poly, lo, hi = _random_case(rng)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # overflow to inf is part of what is compared
            fast, ref = poly.natural(lo, hi), poly.natural_numpy(lo, hi)
            chosen = poly.natural(lo, hi, interval_kernel="compiled"), poly.natural(lo, hi, interval_kernel="numpy")
        assert _same(fast[0], ref[0]) and _same(fast[1], ref[1])
        for a, b in chosen:
            assert _same(a, fast[0]) and _same(b, fast[1])


@needs_kernel
def test_compiled_enclosure_is_bit_identical():
    """The whole enclosure (natural extension and mean-value form in one compiled call) against the
    numpy operations it replaces, on random polynomials and boxes (zero widths, huge and tiny ends)."""
    rng = np.random.default_rng(11)
    import warnings
    for k in range(400):
        poly, lo, hi = _random_case(rng)
        if rng.random() < 0.3:
            j = int(rng.integers(0, 3))
            hi[:, j] = lo[:, j]
        start = np.abs(rng.standard_normal(lo.shape)) * rng.choice([0.0, 1.0, 1e200])
        sm_fast, sm_ref = start.copy(), start.copy()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fast, ref = poly.enclose(lo, hi), poly.enclose_numpy(lo, hi)
            fast_s, ref_s = poly.enclose(lo, hi, sm_fast), poly.enclose_numpy(lo, hi, sm_ref)
            by_name = poly.enclose(lo, hi, interval_kernel="numpy") if k % 10 == 0 else fast   # 40 cases
        assert _same(by_name[0], fast[0]) and _same(by_name[1], fast[1])
        assert _same(fast[0], ref[0]) and _same(fast[1], ref[1])
        assert _same(fast_s[0], fast[0]) and _same(fast_s[1], fast[1]) and _same(ref_s[0], ref[0])   # ends unchanged
        assert _same(sm_fast, sm_ref)                                      # the split measure, bit for bit
        assert np.all(sm_fast[(hi - lo) == 0] == start[(hi - lo) == 0])    # no measure along a flat side


@pytest.mark.slow
@needs_kernel
def test_proof_identical_with_either_interval_path():
    from exo_verify.lyapunov import candidates
    from exo_verify.lyapunov.certify import search_certificate

    gains = {"k1": 28.5, "k2": 20.2, "k3": 25.3}
    cs = search_certificate("dic", "gf5", gains, 1.0)
    assert cs.found
    fast = prove("dic", gains, 1.0, cs.terms, cs.coefficients, interval_kernel="compiled")
    ref = prove("dic", gains, 1.0, cs.terms, cs.coefficients, interval_kernel="numpy")
    assert fast.proven and ref.proven
    assert (fast.n_boxes, fast.v_min, fast.vdot_max, fast.tree) == (ref.n_boxes, ref.v_min, ref.vdot_max, ref.tree)
    assert candidates.family_terms("dic", "gf5") == list(cs.terms)
    fast = prove("dic", gains, 1.0, cs.terms, cs.coefficients, split="smear")
    ref = prove("dic", gains, 1.0, cs.terms, cs.coefficients, split="smear", interval_kernel="numpy")
    assert fast.proven and (fast.n_boxes, fast.tree) == (ref.n_boxes, ref.tree)


def _rows(controller, family, gains, n=6):
    fam = prepare_family(controller, family, gains)
    X = cube_grid(controller, n)
    return fam, evaluate_rates(fam, X, [gains["k1"], gains["k2"], gains["k3"]])


def test_conic_data_is_what_cvxpy_builds():
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(3)
    cases = []
    for _ in range(10):
        P, nf = int(rng.integers(3, 30)), int(rng.integers(1, 7))
        M = [rng.standard_normal((P, nf)) * (rng.random((P, nf)) > 0.2) for _ in range(3)]
        cases.append((*M, rng.standard_normal((nf + int(rng.integers(0, 3)), nf))))
    fam, (T, Td, G) = _rows("dic", "gf6", {"k1": 3.0, "k2": 3.0, "k3": 1.5})
    cases.append((T @ fam.basis, Td @ fam.basis, G @ fam.basis, fam.basis))
    for TB, DB, GB, B in cases:
        for box in (B, np.eye(B.shape[1])):
            nf = B.shape[1]
            v, t = cp.Variable(nf), cp.Variable()
            prob = cp.Problem(cp.Maximize(t), [TB @ v >= t, DB @ v + 0.7 * (GB @ v) <= -t,
                                               DB @ v - 0.7 * (GB @ v) <= -t, box @ v <= 1, box @ v >= -1, t <= 1])
            data = prob.get_problem_data(cp.CLARABEL)[0]
            c, A, b, m = lp.conic_data(TB, DB, GB, box, 0.7)
            ref = data["A"]
            ref.sort_indices()
            A.sort_indices()
            assert np.array_equal(c, data["c"]) and np.array_equal(b, data["b"]) and m == data["dims"].nonneg
            assert np.array_equal(ref.indptr, A.indptr) and np.array_equal(ref.indices, A.indices)
            assert np.array_equal(ref.data, A.data)


@pytest.mark.parametrize("controller,family,gains", [
    ("dic", "gf6", {"k1": 3.0, "k2": 3.0, "k3": 1.5}),
    ("3sta", "gf5", {"k1": 12.0, "k2": 6.0, "k3": 2.0}),
    ("dic", "gf8", {"k1": 23.2, "k2": 3.2, "k3": 24.8}),
])
def test_direct_lp_solution_equals_cvxpy(controller, family, gains):
    pytest.importorskip("cvxpy")
    fam, rows = _rows(controller, family, gains)
    t, w, y = lp.solve_lp(fam, rows, 1.0)
    t0, w0, y0 = lp.solve_lp_cvxpy(fam, rows, 1.0)
    assert t == t0 and np.array_equal(w, w0) and np.array_equal(y, y0)
    assert lp.solve_lp(fam, rows, 1.0, backend="direct")[0] == t
    assert lp.solve_lp(fam, rows, 1.0, backend="cvxpy")[0] == t0


def test_lp_backend_by_keyword_and_environment(monkeypatch):
    """The keyword selects the backend (both reach the same margin on one small LP, to 1e-9 relative:
    they are bit-identical today, tested above, the tolerance only states what is required); an
    unknown name is refused naming the choices; EXO_VERIFY_CVXPY_LP=1 only changes the default."""
    pytest.importorskip("cvxpy")
    from exo_verify import defaults
    from exo_verify.errors import InputError

    fam, rows = _rows("dic", "gf6", {"k1": 3.0, "k2": 3.0, "k3": 1.5}, n=4)
    t_direct = lp.solve_lp(fam, rows, 1.0, backend="direct")[0]
    t_cvxpy = lp.solve_lp(fam, rows, 1.0, backend="cvxpy")[0]
    assert np.isfinite(t_direct) and abs(t_direct - t_cvxpy) <= 1e-9 * max(1.0, abs(t_direct))
    with pytest.raises(InputError, match="unknown LP backend 'highs'; choose from direct, cvxpy"):
        lp.solve_lp(fam, rows, 1.0, backend="highs")
    monkeypatch.delenv("EXO_VERIFY_CVXPY_LP", raising=False)
    assert defaults.strategy_default("lp_backend") == defaults.LP_BACKEND == "direct"
    assert lp.lp_backend() is lp.solve_lp_direct
    monkeypatch.setenv("EXO_VERIFY_CVXPY_LP", "1")
    assert defaults.strategy_default("lp_backend") == "cvxpy" and lp.lp_backend() is lp.solve_lp_cvxpy
    assert lp.lp_backend("direct") is lp.solve_lp_direct          # the keyword wins over the variable
    monkeypatch.setenv("EXO_VERIFY_CVXPY_LP", "0")
    assert lp.lp_backend() is lp.solve_lp_direct


def test_interval_kernel_by_keyword_and_environment(monkeypatch):
    """An unknown interval kernel is refused naming the choices (by the poly, the evaluator and the
    proof); EXO_VERIFY_NUMPY_INTERVALS=1 only changes the default; "numpy" never runs the C kernel."""
    from exo_verify import defaults
    from exo_verify.errors import InputError

    poly = IntervalPoly({(1, 2, 0): Fraction(3, 7), (0, 0, 4): Fraction(-2)})
    lo, hi = np.full((2, 3), 0.25), np.full((2, 3), 0.5)
    with pytest.raises(InputError, match="unknown interval kernel 'c'; choose from compiled, numpy"):
        poly.natural(lo, hi, interval_kernel="c")
    with pytest.raises(InputError, match="choose from compiled, numpy"):
        prove("dic", {"k1": 3.0, "k2": 3.0, "k3": 1.5}, 1.0, [], [], interval_kernel="fast")
    assert natural_c.kernel("numpy") is None
    monkeypatch.delenv("EXO_VERIFY_NUMPY_INTERVALS", raising=False)
    assert defaults.strategy_default("interval_kernel") == defaults.INTERVAL_KERNEL == "compiled"
    assert natural_c.kernel() is natural_c.kernel("compiled")
    for value in ("1", "true", "yes"):
        monkeypatch.setenv("EXO_VERIFY_NUMPY_INTERVALS", value)
        assert defaults.strategy_default("interval_kernel") == "numpy" and natural_c.kernel() is None
    assert (natural_c.kernel("compiled") is not None) == KERNEL_BUILT     # the keyword wins over the variable
    a, b = poly.natural(lo, hi), poly.natural(lo, hi, interval_kernel="compiled")
    assert _same(a[0], b[0]) and _same(a[1], b[1])
    with pytest.raises(ValueError, match="choose from lp_backend, interval_kernel"):
        defaults.strategy_default("split")


def test_chunked_rates_equal_a_plain_call():
    gains = {"k1": 3.0, "k2": 3.0, "k3": 1.5}
    fam = prepare_family("dic", "gf6", gains)
    X = np.random.default_rng(0).uniform(-1, 1, (700, 3))      # several chunks and a remainder
    got = evaluate_rates(fam, X, [3.0, 3.0, 1.5], 1.0)
    ref = fam.rates.map(X.shape[0])((X * fam.scale).T, np.tile([[3.0], [3.0], [1.5]], (1, 700)), 1.0)
    for a, b in zip(got, ref):
        assert np.array_equal(a, np.array(b).T)


@needs_kernel
def test_compiled_bounds_of_a_batch_are_bit_identical():
    """Evaluator.bounds in one compiled call (every group of side signs and contacts at once) against
    the group-by-group enclosures, compiled and numpy, on random boxes of the section's faces (some
    touching the coordinate planes, some flat), with the smear measure."""
    from exo_verify.lyapunov.certify import search_certificate
    from exo_verify.lyapunov.proof.enclosure import Evaluator
    from exo_verify.lyapunov.proof.field import derive

    gains = {"k1": 28.5, "k2": 20.2, "k3": 25.3}
    cs = search_certificate("dic", "gf5", gains, 1.0)
    ev = Evaluator(derive("dic", gains, 1.0, list(cs.terms), list(cs.coefficients)))
    rng = np.random.default_rng(5)
    n = 500
    lo = rng.uniform(0, 1, (n, 3)) * (rng.random((n, 3)) > 0.25)
    hi = np.minimum(lo + rng.uniform(0, 0.3, (n, 3)) * (rng.random((n, 3)) > 0.1), 1.0)
    face = rng.integers(0, 3, n)
    lo[np.arange(n), face] = hi[np.arange(n), face] = 1.0
    signs = rng.choice([-1, 1], (n, 3))
    outs = []
    ev_numpy = Evaluator(ev.d, interval_kernel="numpy")
    for how in ("compiled", "groups", "numpy"):
        sm = np.zeros((n, 3))
        if how == "compiled":
            got = ev.compiled_bounds(lo, hi, signs, sm)
        else:
            got = (ev if how == "groups" else ev_numpy).group_bounds(lo, hi, signs, sm)
        outs.append((got, sm))
    assert ev_numpy.compiled_bounds(lo, hi, signs) is None      # the numpy kernel never calls the C one
    (c, cs_), (g, gs), (u, us) = outs
    for a, b in ((c, g), (c, u)):
        assert _same(a[0], b[0]) and _same(a[1], b[1])
    assert _same(cs_, gs) and _same(cs_, us) and (cs_ > 0).any()
