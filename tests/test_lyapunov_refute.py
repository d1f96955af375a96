"""Adversarial simulation of the scalar error system."""

import pytest

from exo_verify.lyapunov import refute


@pytest.mark.slow
def test_k3_below_delta_diverges():
    r = refute("dic", {"k1": 3.0, "k2": 2.0, "k3": 0.9}, 1.0)
    assert r.refuted and r.policy and r.initial_state is not None


def test_certified_set_converges_under_every_policy():
    r = refute("dic", {"k1": 37.3, "k2": 16.2, "k3": 28.2}, 1.0)
    assert not r.refuted


def test_3sta_runs_with_psi_policy():
    r = refute("3sta", {"k1": 20.1, "k2": 5.5, "k3": 5.2}, 1.0)
    assert not r.refuted and r.n_trajectories == 44


@pytest.mark.slow
def test_small_gains_k3_slightly_above_delta_diverge():
    """The case of the verification notes: small gains, k3 only slightly above Delta."""
    r = refute("dic", {"k1": 1.0, "k2": 1.0, "k3": 1.1}, 1.0)
    assert r.refuted and "diverges" in r.summary()


def test_large_transient_is_not_a_refutation():
    """Table 1 DIC joint 2 at Delta = 1: N first grows ~3.5x, then converges."""
    assert not refute("dic", {"k1": 23.2, "k2": 3.2, "k3": 24.8}, 1.0).refuted


@pytest.mark.slow
def test_large_transient_converges_with_a_five_times_smaller_step():
    assert not refute("dic", {"k1": 23.2, "k2": 3.2, "k3": 24.8}, 1.0, h=2e-5, steps=2_000_000,
                      chunk=100_000).refuted


def test_slow_convergence_k3_close_to_delta_is_not_a_refutation():
    assert not refute("3sta", {"k1": 20.1, "k2": 5.5, "k3": 5.2}, 5.0).refuted
