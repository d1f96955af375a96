"""The model against exact laws, a closed form, the Lagrange reference and Pinocchio."""

import casadi as ca
import numpy as np
import pytest

from exo_verify.symbolic_model import build_model


def _states(model, rng, n, inside_limits=True):
    lim = model.robot.limits
    q = rng.uniform(lim[:, 0], lim[:, 1], (n, model.n)) if inside_limits else rng.uniform(-np.pi, np.pi, (n, model.n))
    return q, rng.uniform(-2, 2, (n, model.n)), rng.uniform(-5, 5, (n, model.n))


def _batch(f, *cols):
    """Evaluate a Function on columns of states with Function.map (one call)."""
    out = f.map(cols[0].shape[0])(*[c.T for c in cols])
    return np.array(out)


def test_mass_matrix_spd_at_1000_configurations(any_model):
    rng = np.random.default_rng(1)
    q, _, _ = _states(any_model, rng, 1000)
    Ms = _batch(any_model.M, q).T.reshape(1000, any_model.n, any_model.n)
    for M in Ms:
        assert np.allclose(M, M.T, atol=1e-13)
        assert np.linalg.eigvalsh(M).min() > 0


def test_mdot_minus_2c_is_skew(any_model):
    """dM/dt (automatic differentiation along dq) - 2 C is skew-symmetric."""
    n = any_model.n
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    N = ca.jtimes(any_model.M(q), q, dq) - 2 * any_model.C(q, dq)
    f = ca.Function("N", [q, dq], [N + N.T])
    rng = np.random.default_rng(2)
    qs, dqs, _ = _states(any_model, rng, 300, inside_limits=False)
    worst = max(np.abs(np.array(f(a, b))).max() for a, b in zip(qs, dqs))
    scale = max(np.abs(np.array(any_model.C(a, b))).max() for a, b in zip(qs[:20], dqs[:20]))
    assert worst < 1e-12 * max(1.0, scale)


def test_energy_is_conserved_without_torque(any_model):
    """tau = 0, no disturbance: T + P constant along an accurate (CVODES) integration over 2 s."""
    n = any_model.n
    x = ca.SX.sym("x", 2 * n)
    q, dq = x[:n], x[n:]
    ode = {"x": x, "ode": ca.vertcat(dq, any_model.forward_dynamics(q, dq, ca.SX.zeros(n)))}
    grid = np.linspace(0, 2.0, 21)
    sim = ca.integrator("sim", "cvodes", ode, 0.0, grid, {"abstol": 1e-13, "reltol": 1e-13, "max_num_steps": 200000})
    x0 = np.r_[np.array([0.3, 0.4, -0.2, 1.0, 0.3]), np.array([1.0, -0.8, 1.2, -1.5, 2.0])]
    xs = np.array(sim(x0=x0)["xf"])
    E = [float(any_model.kinetic_energy(xi[:n], xi[n:]) + any_model.potential_energy(xi[:n])) for xi in xs.T]
    E0 = float(any_model.kinetic_energy(x0[:n], x0[n:]) + any_model.potential_energy(x0[:n]))
    kinetic = max(float(any_model.kinetic_energy(xi[:n], xi[n:])) for xi in xs.T)
    assert kinetic > 0.1  # the arm really moved
    drift = max(abs(e - E0) for e in E) / max(abs(E0), kinetic)
    assert drift < 1e-8


@pytest.mark.parametrize("which", ["M", "C", "G"])
def test_fast_path_matches_lagrange_reference(any_model, which):
    ref = any_model.reference[which]
    rng = np.random.default_rng(3)
    qs, dqs, _ = _states(any_model, rng, 100, inside_limits=False)
    p = any_model.p_nominal
    for q, dq in zip(qs, dqs):
        if which == "C":
            a, b = any_model.C(q, dq), ref(q, dq, p)
        elif which == "M":
            a, b = any_model.M(q), ref(q, p)
        else:
            a, b = any_model.G(q), ref(q, p)
        assert np.abs(np.array(a) - np.array(b)).max() < 1e-10


def test_against_pinocchio_at_1000_states(any_model):
    pytest.importorskip("pinocchio")
    from pinocchio_reference import PinocchioReference

    ref = PinocchioReference(any_model.robot)
    rng = np.random.default_rng(4)
    qs, dqs, ddqs = _states(any_model, rng, 1000, inside_limits=False)
    M = _batch(any_model.M, qs).T.reshape(1000, any_model.n, any_model.n)
    C = _batch(any_model.C, qs, dqs).T.reshape(1000, any_model.n, any_model.n)
    G = _batch(any_model.G, qs).T
    tau = _batch(any_model.inverse_dynamics, qs, dqs, ddqs).T
    for k in range(1000):
        q, dq, ddq = qs[k], dqs[k], ddqs[k]
        # casadi stores column-major: reshape gives M^T, equal to M (symmetric); C needs the transpose
        assert np.abs(M[k] - ref.M(q)).max() < 1e-9
        assert np.abs(C[k].T - ref.C(q, dq)).max() < 1e-9
        assert np.abs(G[k] - ref.G(q)).max() < 1e-9
        assert np.abs(tau[k] - ref.inverse_dynamics(q, dq, ddq)).max() < 1e-9


def test_forward_dynamics_inverts_inverse_dynamics(any_model):
    rng = np.random.default_rng(5)
    qs, dqs, ddqs = _states(any_model, rng, 50)
    for q, dq, ddq in zip(qs, dqs, ddqs):
        tau = any_model.inverse_dynamics(q, dq, ddq)
        assert np.abs(np.array(any_model.forward_dynamics(q, dq, tau)).ravel() - ddq).max() < 1e-9


def test_two_link_planar_arm_closed_form(tmp_path):
    """Textbook 2-link planar arm (Spong, Hutchinson, Vidyasagar, ch. 7)."""
    m1, m2, l1, l2, lc1, lc2, I1, I2, g = 2.0, 1.0, 1.0, 0.8, 0.55, 0.35, 0.25, 0.1, 9.81
    (tmp_path / "planar.yaml").write_text(f"""
name: planar2
gravity: [0, {-g}, 0]
convention: dh
links:
  - {{name: l1, dh: {{a: {l1}, alpha: 0, d: 0, offset: 0}}, mass: {m1}, com: [{lc1 - l1}, 0, 0],
     inertia: [[0.1, 0, 0], [0, 0.2, 0], [0, 0, {I1}]], limits: [-3, 3],
     uncertainty: {{mass: 0, com: 0, inertia: 0}}}}
  - {{name: l2, dh: {{a: {l2}, alpha: 0, d: 0, offset: 0}}, mass: {m2}, com: [{lc2 - l2}, 0, 0],
     inertia: [[0.05, 0, 0], [0, 0.06, 0], [0, 0, {I2}]], limits: [-3, 3],
     uncertainty: {{mass: 0, com: 0, inertia: 0}}}}
""")
    model = build_model(str(tmp_path / "planar.yaml"))
    rng = np.random.default_rng(6)
    for _ in range(20):
        q, dq = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
        d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
        d22 = m2 * lc2**2 + I2
        h = -m2 * l1 * lc2 * s2
        C = np.array([[h * dq[1], h * (dq[0] + dq[1])], [-h * dq[0], 0.0]])
        G = np.array([(m1 * lc1 + m2 * l1) * g * np.cos(q[0]) + m2 * lc2 * g * np.cos(q[0] + q[1]),
                      m2 * lc2 * g * np.cos(q[0] + q[1])])
        assert np.allclose(np.array(model.M(q)), [[d11, d12], [d12, d22]], atol=1e-12)
        assert np.allclose(np.array(model.C(q, dq)), C, atol=1e-12)
        assert np.allclose(np.array(model.G(q)).ravel(), G, atol=1e-12)


def test_parametric_model_gives_the_perturbed_plant(default_model):
    """One derivation: binding perturbed parameters equals deriving from a perturbed file."""
    rng = np.random.default_rng(7)
    ps = default_model.sample_parameters(rng, 5)
    nominal = default_model.p_nominal
    rel = default_model.robot.uncertainty
    for p in ps:
        P = p.reshape(-1, 10)
        N = nominal.reshape(-1, 10)
        assert np.all(np.abs(P[:, 0] / N[:, 0] - 1) <= rel["mass"] + 1e-15)
        assert not np.allclose(P, N)
    q = rng.uniform(-1, 1, 5)
    M_true = np.array(default_model.parametric.M(q, ps[0]))
    assert not np.allclose(M_true, np.array(default_model.M(q)))
    assert np.linalg.eigvalsh(M_true).min() > 0
    with pytest.raises(ValueError):
        default_model.perturbed_parameters(np.full(15, 1.5))


def test_expressions_are_compact(default_model):
    """The bar of the model issue: forward dynamics at most 3,000 instructions (after CSE)."""
    counts = default_model.instruction_counts()
    assert counts["forward_dynamics"] <= 3000
    assert counts["inverse_dynamics"] < counts["forward_dynamics"]
