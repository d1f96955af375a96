"""Interval evaluation of CasADi Functions: enclosure, tightness, rigorous sin/cos, knots, errors.

The reference values come from paths the evaluator does not use: CasADi's own float evaluation,
an mpmath walk of the same instructions at 120 bits, python-flint's Arb at 200 bits, and exact
rationals for the new elementary operations.
"""

from fractions import Fraction as F

import casadi as ca
import mpmath
import numpy as np
import pytest
from flint import arb, ctx

from exo_verify import intervals as iv
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import build_model
from exo_verify.symbolic_model.interval_eval import IntervalFunction, UnsupportedOperation, cos, fmod, sin


@pytest.fixture(scope="module")
def model():
    return build_model()


def _boxes(f, rng, n_boxes, width, model):
    """Random boxes (lo, hi) per input and points inside them, shape (n_boxes, numel)."""
    boxes, points = [], []
    for i in range(f.n_in()):
        k = f.numel_in(i)
        if f.name_in(i) == "p":
            c = np.tile(model.p_nominal, (n_boxes, 1))
            w = np.abs(c) * 0.1 * width
        else:
            c = rng.uniform(-1.5, 1.5, (n_boxes, k))
            w = rng.uniform(0.0, width, (n_boxes, k))
        boxes.append((c - w, c + w))
        points.append([c - w + 2 * w * rng.uniform(0, 1, (n_boxes, k)) for _ in range(4)])
    return boxes, points


def _float_values(f, args):
    """CasADi float evaluation at points (n, numel) per input: list of (n, r, c) per output."""
    n = args[0].shape[0]
    out = f.map(n)(*[a.T for a in args])
    out = [out] if f.n_out() == 1 else out
    return [np.asarray(v).T.reshape(n, f.size2_out(i), f.size1_out(i)).transpose(0, 2, 1) for i, v in enumerate(out)]


@pytest.mark.parametrize("name", ["M", "inverse_dynamics", "forward_dynamics"])
def test_model_functions_enclose_float_values_in_random_boxes(model, name):
    f = getattr(model.parametric, name)
    rng = np.random.default_rng(3)
    width = 1e-5 if name == "forward_dynamics" else 0.05   # the symbolic solve needs narrow boxes
    boxes, points = _boxes(f, rng, 300, width, model)
    enclosure = IntervalFunction(f)(*boxes)
    finite = np.mean([np.all(np.isfinite(lo[b])) and np.all(np.isfinite(hi[b]))
                      for lo, hi in enclosure for b in range(300)])
    assert finite >= 0.9
    for j in range(4):
        for (lo, hi), v in zip(enclosure, _float_values(f, [p[j] for p in points])):
            assert np.all(lo <= v) and np.all(v <= hi)


def _mp_walk(f, args):
    """Outputs of f at one point, walking its instructions in mpmath (120 bits): an independent path."""
    ops = {ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b, ca.OP_MUL: lambda a, b: a * b,
           ca.OP_DIV: lambda a, b: a / b, ca.OP_NEG: lambda a: -a, ca.OP_SQ: lambda a: a * a,
           ca.OP_TWICE: lambda a: 2 * a, ca.OP_SIN: mpmath.sin, ca.OP_COS: mpmath.cos, ca.OP_SQRT: mpmath.sqrt,
           ca.OP_ASSIGN: lambda a: a}
    work = {}
    outs = [[None] * f.numel_out(i) for i in range(f.n_out())]
    with mpmath.workprec(120):
        for k in range(f.n_instructions()):
            op, ins, o = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_CONST:
                work[o[0]] = mpmath.mpf(float(f.instruction_constant(k)))
            elif op == ca.OP_INPUT:
                work[o[0]] = mpmath.mpf(float(args[ins[0]][ins[1]]))
            elif op == ca.OP_OUTPUT:
                outs[o[0]][o[1]] = work[ins[0]]
            else:
                work[o[0]] = ops[op](*[work[i] for i in ins])
    return outs


@pytest.mark.parametrize("name", ["M", "inverse_dynamics"])
def test_degenerate_boxes_are_tight_and_contain_the_exact_value(model, name):
    f = getattr(model.parametric, name)
    rng = np.random.default_rng(4)
    boxes, points = _boxes(f, rng, 25, 0.0, model)
    enclosure = IntervalFunction(f)(*[(p[0], p[0]) for p in points])
    for b in range(25):
        exact = _mp_walk(f, [p[0][b] for p in points])
        for (lo, hi), values in zip(enclosure, exact):
            lo_b, hi_b = lo[b].T.ravel(), hi[b].T.ravel()      # column-major, like the nonzeros
            for i, x in enumerate(values):
                assert F(lo_b[i]) <= F(mpmath.nstr(x, 40)) + F(1, 10 ** 30)
                assert F(mpmath.nstr(x, 40)) - F(1, 10 ** 30) <= F(hi_b[i])
                assert hi_b[i] - lo_b[i] <= 1e-10 * max(1.0, abs(float(x)))


def _arb_sin(x: float, sine=True):
    with ctx.workprec(200):
        return arb(x).sin() if sine else arb(x).cos()


def test_sin_cos_are_rigorous_at_hard_points():
    hard = [0.0, 1e-300, np.pi / 2, np.pi, 3 * np.pi / 2, 2 * np.pi, 355.0, 1e6 * np.pi, 2.0 ** 60, 1e22,
            -1e22, 1.7976931348623157e308, 5e-324]
    hard += [k * np.pi / 2 for k in range(-40, 41)] + [float(np.nextafter(k * np.pi / 2, np.inf)) for k in range(40)]
    x = np.array(hard)
    for fn, sine in ((sin, True), (cos, False)):
        lo, hi = fn((x, x))
        for i, v in enumerate(hard):
            y = _arb_sin(v, sine)       # |sin|, |cos| <= 1 where Arb cannot separate the value from +-1
            assert (arb(float(lo[i])) <= y or lo[i] <= -1.0) and (y <= arb(float(hi[i])) or hi[i] >= 1.0), (fn, v)
            assert hi[i] - lo[i] <= 4e-16                          # a few ulps for a point


def test_sin_cos_of_wide_and_critical_intervals():
    rng = np.random.default_rng(5)
    centre = np.concatenate([rng.uniform(-50, 50, 300), np.arange(-20, 21) * np.pi / 2])
    width = np.concatenate([rng.uniform(0, 8, 300), np.full(41, 1e-9)])
    lo_x, hi_x = centre - width, centre + width
    for fn, sine in ((sin, True), (cos, False)):
        lo, hi = fn((lo_x, hi_x))
        assert np.all(lo >= -1) and np.all(hi <= 1)
        for i in range(len(centre)):
            grid = np.linspace(lo_x[i], hi_x[i], 60)
            values = [float(_arb_sin(float(t), sine).mid()) for t in grid]
            assert lo[i] <= min(values) + 1e-15 and max(values) - 1e-15 <= hi[i]
        phase = np.pi / 2 if sine else 0.0
        at_max = np.isclose(np.mod(centre[300:] - phase, 2 * np.pi), 0) | np.isclose(
            np.mod(centre[300:] - phase, 2 * np.pi), 2 * np.pi)
        assert np.all(hi[300:][at_max] == 1.0)                    # the maximum inside is found
    lo, hi = sin((np.array([0.0]), np.array([7.0])))
    assert lo[0] == -1.0 and hi[0] == 1.0


def test_new_elementary_operations_enclose_exact_results():
    rng = np.random.default_rng(6)
    n = 400
    lo_a, lo_b = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
    a, b = (lo_a, lo_a + rng.uniform(0, 2, n)), (lo_b, lo_b + rng.uniform(0, 2, n))
    for op, exact in ((iv.sub, lambda x, y: x - y), (iv.div, lambda x, y: x / y)):
        lo, hi = op(a, b)
        for i in range(0, n, 5):
            if not (np.isfinite(lo[i]) and np.isfinite(hi[i])):
                assert b[0][i] <= 0 <= b[1][i]                   # only a divisor containing 0
                continue
            for x in (F(a[0][i]), F(a[1][i]), (F(a[0][i]) + F(a[1][i])) / 2):
                for y in (F(b[0][i]), F(b[1][i])):
                    assert F(lo[i]) <= exact(x, y) <= F(hi[i])
    for k in (2, 3, 4, 5, -2):
        lo, hi = iv.pown(a, k)
        for i in range(0, n, 5):
            inside = [F(a[0][i]), F(a[1][i])] + ([F(0)] if a[0][i] < 0 < a[1][i] else [])
            for x in inside:
                if (x != 0 or k > 0) and np.isfinite(lo[i]):
                    assert F(lo[i]) <= x ** k <= F(hi[i])
    lo, hi = iv.sqr(a)
    assert np.all(lo >= 0)
    s_lo, s_hi = iv.sqrt((np.abs(a[0]), np.abs(a[0]) + 1))
    assert np.all(s_lo ** 2 <= np.abs(a[0]) * (1 + 1e-15)) and np.all(s_hi ** 2 >= (np.abs(a[0]) + 1) * (1 - 1e-15))
    cases = ((5.0, 5.5, 4.0, (1.0, 1.5)), (3.9, 4.1, 4.0, (0.0, 4.0)), (-1.0, -0.5, 4.0, (-1.0, -0.5)))
    for x_lo, x_hi, y, expect in cases:
        lo, hi = fmod((np.array([x_lo]), np.array([x_hi])), (np.array([y]), np.array([y])))
        assert lo[0] <= expect[0] + 1e-12 and expect[1] - 1e-12 <= hi[0]
        for t in np.linspace(x_lo, x_hi, 21):
            assert lo[0] <= np.fmod(t, y) <= hi[0]


@pytest.mark.parametrize("name", ["shoulder-rotation", "reaching"])
def test_piecewise_trajectories_enclosed_and_tight_across_knots(name):
    sc = get_scenario(name)
    t = ca.SX.sym("t")
    f = ca.Function("traj", [t], [ca.densify(v) for v in (*sc.desired(t), sc.jerk(t))])
    edges = np.linspace(0.0, sc.period, 401)
    edges[[100, 200, 300]] = [sc.period / 4, sc.period / 2, 3 * sc.period / 4]   # knots on box edges too
    enclosure = IntervalFunction(f)((edges[:-1], edges[1:]))
    for a in np.linspace(0, 1, 9):
        tt = edges[:-1] + a * (edges[1:] - edges[:-1])
        for (lo, hi), v in zip(enclosure, _float_values(f, [tt[:, None]])):
            assert np.all(lo <= v) and np.all(v <= hi)
    q_lo, q_hi = enclosure[0]
    assert np.max(q_hi - q_lo) < 0.2              # no box spans the stroke (width of a stroke: 1-2 rad)


def test_unsupported_operation_is_named():
    x = ca.SX.sym("x")
    with pytest.raises(UnsupportedOperation, match="OP_EXP"):
        IntervalFunction(ca.Function("f", [x], [ca.exp(x)]))
    with pytest.raises(UnsupportedOperation, match="sparse"):
        IntervalFunction(ca.Function("g", [x], [ca.SX(ca.Sparsity(2, 1), 0)]))


def test_larger_boxes_give_larger_enclosures(model):
    f = model.parametric.inverse_dynamics
    rng = np.random.default_rng(7)
    boxes, _ = _boxes(f, rng, 50, 0.02, model)
    fn = IntervalFunction(f)
    small = fn(*boxes)
    big = fn(*[(lo - 0.01 * np.abs(lo) - 1e-3, hi + 0.01 * np.abs(hi) + 1e-3) for lo, hi in boxes])
    for (s_lo, s_hi), (b_lo, b_hi) in zip(small, big):
        assert np.all(b_lo <= s_lo) and np.all(s_hi <= b_hi)
