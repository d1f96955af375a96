"""The forward dynamics' solve by the LDL^T factorisation of the mass matrix
(exo_verify/symbolic_model/linalg.py), against LAPACK and against CasADi's generic solve."""

import casadi as ca
import numpy as np
import pytest

from exo_verify.symbolic_model.linalg import spd_solve


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7])
def test_spd_solve_matches_lapack_on_random_spd_matrices(n):
    rng = np.random.default_rng(n)
    A = ca.SX.sym("A", n, n)
    b = ca.SX.sym("b", n)
    f = ca.Function("f", [A, b], [spd_solve(A, b)])
    for _ in range(20):
        R = rng.standard_normal((n, n))
        M = R @ R.T + 0.1 * np.eye(n)              # symmetric positive definite, condition up to ~1e3
        rhs = rng.standard_normal(n)
        x = np.array(f(M, rhs)).ravel()
        ref = np.linalg.solve(M, rhs)
        assert np.allclose(M @ x, rhs, rtol=0, atol=1e-10 * np.linalg.norm(rhs) * np.linalg.cond(M))
        assert np.allclose(x, ref, rtol=1e-9, atol=1e-12)


def test_only_the_lower_triangle_is_read():
    M = ca.SX.sym("M", 3, 3)
    x = spd_solve(M, ca.SX.sym("b", 3))
    used = {str(s) for s in ca.symvar(x)}
    assert used.isdisjoint({str(M[0, 1]), str(M[0, 2]), str(M[1, 2])})


def test_the_model_forward_dynamics_is_the_generic_solve_with_fewer_instructions(default_model):
    """The same accelerations as CasADi's generic (QR) solve of M ddq = tau - C dq - G, in fewer
    instructions (the reason for the factorisation)."""
    m = default_model
    n = m.n
    q, dq, tau = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("tau", n)
    h = m.inverse_dynamics(q, dq, ca.SX.zeros(n))
    generic = ca.Function("fd_qr", [q, dq, tau], [ca.solve(m.M(q), tau - h)], {"cse": True})
    assert m.forward_dynamics.n_instructions() < 0.9 * generic.n_instructions()
    rng = np.random.default_rng(5)
    for _ in range(10):
        args = [rng.uniform(-2, 2, n), rng.uniform(-3, 3, n), rng.uniform(-20, 20, n)]
        a, b = np.array(m.forward_dynamics(*args)).ravel(), np.array(generic(*args)).ravel()
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10)
