"""The robot-level condition of one joint: exact algebra with b, enclosures, proof, capacity scaling."""

from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from exo_verify.lyapunov import prove, read_certificate
from exo_verify.lyapunov.proof.field import NotProvable
from exo_verify.lyapunov.robot.joint_condition import derive_joint
from exo_verify.lyapunov.robot.joint_enclosure import JointEvaluator, pow_lower, pow_upper
from exo_verify.lyapunov.robot.joint_proof import kappa_lower, prove_joint
from exo_verify.lyapunov.robot.rates import evaluate, robot_rates_function

FIX = Path(__file__).parent / "fixtures"


#: the per-joint certificates these tests use: the Table 1 fixtures' gf5 / gf6 entries (DIC joints 3 and 4,
#: every 3-STA joint), as in the certificates written before gf7 and gf8 joined --family auto
_SOURCES = {"dic_cert.json": ("dic_nold_cert.json", (3, 4)), "sta_cert.json": ("sta_nold_cert.json", (1, 2, 3, 4, 5))}


def _entries(name):
    file, joints = _SOURCES[name]
    return [e for e in read_certificate(FIX / "regression" / file) if e["joint"] in joints]


@pytest.mark.parametrize("name", ["dic_cert.json", "sta_cert.json"])
def test_b_equal_one_reproduces_the_per_joint_proof_bit_for_bit(name):
    for e in _entries(name)[:2]:
        a = prove(e["controller"], e["gains"], e["delta"], e["terms"], e["coefficients"])
        b = prove_joint(e["controller"], e["gains"], e["terms"], e["coefficients"], (1, 1), e["delta"])
        assert a.proven and b.proven
        assert (a.v_min, a.vdot_max, a.n_boxes) == (b.v_min, b.phi_max, b.n_boxes)


def test_3sta_cancellation_does_not_depend_on_b():
    e = _entries("sta_cert.json")[0]
    jp = derive_joint("3sta", e["gains"], e["terms"], e["coefficients"], [F(1, 2), F(1), F(3, 2)])
    assert jp.n_cancelled > 0 and len(jp.nominal) == 3          # cancelled at every b
    bad = list(e["coefficients"])
    k = next(i for i, t in enumerate(e["terms"]) if t.powers[0] == F(2, 3) and bad[i] != 0)
    bad[k] *= F(101, 100)
    with pytest.raises(NotProvable, match="not cancelled"):
        derive_joint("3sta", e["gains"], e["terms"], bad, [F(1)])


@pytest.mark.parametrize("a,c", [(3, 2), (4, 3), (5, 4)])
def test_fractional_powers_are_rigorous(a, c):
    rng = np.random.default_rng(a)
    A = np.concatenate([rng.uniform(0, 10, 500), 10.0 ** rng.uniform(-300, 300, 500), [0.0, 1.0, 4.0, 8.0]])
    up, lo = pow_upper(A, a, c), pow_lower(A, a, c)
    normal = (A > 1e-150) & (A < 1e150)               # where A^(a/c) is a normal float
    assert np.all(np.isfinite(up[A < 1e50])) and np.all(lo[normal] > 0)
    for x, upper, lower in zip(A, up, lo):
        X = F(x) ** a
        assert upper == np.inf or F(upper) ** c >= X      # +inf is a valid (useless) bound
        assert F(lower) ** c <= X and lower <= upper


@pytest.mark.parametrize("name", ["dic_cert.json", "sta_cert.json"])
def test_enclosures_contain_an_independent_casadi_evaluation(name):
    """Phi from the exact algebra, enclosed on small boxes, contains Phi computed from CasADi's own
    V-dot with b (rates.py) at points of the boxes."""
    e = _entries(name)[0]
    c, g, terms = e["controller"], e["gains"], e["terms"]
    b_vals, delta, alpha, eta = (F(4, 5), F(6, 5)), F(e["delta"]), F(1, 3), F(1, 7)
    jp = derive_joint(c, g, terms, e["coefficients"], b_vals)
    ev = JointEvaluator(jp, delta, alpha, eta)
    m = int(jp.degree)
    f = robot_rates_function(c, terms)
    rng = np.random.default_rng(3)
    n = 400
    x = rng.uniform(-1, 1, (n, 3))
    k = rng.integers(0, 3, n)
    x[np.arange(n), k] = np.sign(x[np.arange(n), k])
    x[np.abs(x) < 1e-3] = 1e-3
    w = np.array([float(v) for v in e["coefficients"]])
    s = np.sign(x[:, 1 if c == "3sta" else 0])       # the switching sign on each side
    T, N0, N1, G, D, U = evaluate(f, x, [g["k1"], g["k2"], g["k3"]], s)
    phi_ref = np.full(n, -np.inf)
    for b in b_vals:
        for pm in (1, -1):
            val = (N0 + float(b) * N1) @ w + pm * float(delta) * (G @ w)
            phi_ref = np.maximum(phi_ref, val)
    phi_ref += float(alpha) * np.abs(D @ w) ** ((m - 1) / (m - 2)) + float(eta) * np.abs(U) ** (m - 1)
    signs = np.where(x > 0, 1, -1).astype(np.int64)
    u = np.abs(x)
    for half in (0.0, 1e-3):
        lo, hi = np.maximum(u - half, 0.0), u + half
        lo[np.arange(n), k] = hi[np.arange(n), k] = u[np.arange(n), k]
        vlo, wup = ev.bounds(lo, hi, signs)
        tol = 1e-9 * (1 + np.abs(phi_ref))
        assert np.all(phi_ref <= wup + tol)
        assert np.all(vlo <= T @ w + 1e-9 * (1 + np.abs(T @ w)))
        if half == 0.0:
            _, wlo = ev.point_values(u, signs)
            assert np.all(wlo <= phi_ref + tol)


def test_capacity_is_invariant_under_rescaling_of_v():
    """V -> s V maps the provable pair (alpha, eta) to (alpha s^(-1/(m-2)), s eta): with s = 16 and
    m = 6 the exponent is exact, and the rescaled certificate proves at the mapped pair."""
    e = read_certificate(FIX / "dic_gf6_certificate.json")[0]      # degree 6
    c, g, terms, coeffs = e["controller"], e["gains"], e["terms"], e["coefficients"]
    alpha, s = F(1, 10 ** 7), F(16)
    base = None
    for eta in (F(10), F(1), F(1, 10), F(1, 100)):
        base = prove_joint(c, g, terms, coeffs, (1, 1), e["delta"], alpha, eta)
        if base.proven:
            break
    assert base.proven, base.reason
    scaled = prove_joint(c, g, terms, [s * v for v in coeffs], (1, 1), e["delta"], alpha / 2, s * eta)
    assert scaled.proven, scaled.reason                  # 16^(-1/4) = 1/2
    assert scaled.v_min == pytest.approx(16 * base.v_min, rel=1e-9)
    assert scaled.phi_max == pytest.approx(16 * base.phi_max, rel=1e-6)


def test_coupling_terms_can_break_the_proof():
    e = read_certificate(FIX / "dic_gf6_certificate.json")[0]
    res = prove_joint(e["controller"], e["gains"], e["terms"], e["coefficients"], (1, 1), e["delta"], 0, F(10) ** 6)
    assert not res.proven and res.failing_box is not None


def test_kappa_lower_is_checked_exactly():
    for phi, vmax, m in [(0.3, 2.0, 4), (1e-9, 1e3, 6), (2.0, 1e-4, 5)]:
        k = kappa_lower(phi, vmax, m)
        assert 0 < k and F(k) ** m * F(vmax) ** (m - 1) <= F(phi) ** m
        assert k == pytest.approx(phi / vmax ** ((m - 1) / m), rel=1e-12)


def test_a_rate_target_raises_the_proven_rate_and_no_point_refutes_it():
    """The proof at a rate target shows Phi <= -kappa V^((m-1)/m) with kappa at least the target; at
    random points of the section a rigorous lower bound of Phi never exceeds -kappa V^((m-1)/m) (with V
    bounded above): such a point would refute the proven rate."""
    from exo_verify.lyapunov.proof.branch_and_bound import is_even, section
    from exo_verify.lyapunov.robot.joint_proof import face_grid

    e = _entries("dic_cert.json")[0]
    plain = prove_joint(e["controller"], e["gains"], e["terms"], e["coefficients"], (1, 1), e["delta"])
    aimed = prove_joint(e["controller"], e["gains"], e["terms"], e["coefficients"], (1, 1), e["delta"],
                        rate_target="auto", velocity_ratios=True)
    assert plain.proven and aimed.proven and plain.rate_target == 0
    assert aimed.rate_target > 0 and aimed.kappa >= aimed.rate_target and aimed.kappa > 10 * plain.kappa
    assert len(aimed.velocity_ratios) == 3 and all(0 < r < np.inf for r in aimed.velocity_ratios)
    jp = derive_joint(e["controller"], e["gains"], e["terms"], e["coefficients"], [F(1)])
    ev = JointEvaluator(jp, e["delta"], 0, 0)
    lo, hi, sg = face_grid(is_even(e["terms"], e["coefficients"]), section(float(e["delta"])), 24)
    rng = np.random.default_rng(5)
    x = lo + rng.uniform(0, 1, lo.shape) * (hi - lo)
    v_up, phi_lo = ev.point_values(x, sg)
    m = int(jp.degree)
    assert np.all(phi_lo <= -aimed.kappa * v_up ** ((m - 1) / m) * (1 - 1e-9))
    # and the sampled rate is within the ladder of shares of the proven one (0.05 x the sampled rate or more)
    assert np.min(-phi_lo / v_up ** ((m - 1) / m)) < 25 * aimed.kappa
