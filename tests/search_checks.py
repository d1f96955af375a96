"""Shared check of the search tests: a search's coefficients, made exact, pass the interval proof."""

from __future__ import annotations

from exo_verify.lyapunov import exact_coefficients, prove_certificate


def assert_proven(controller: str, family: str, gains: dict, fam, res) -> None:
    """The search result ``res`` (of prepared family ``fam`` at ``gains``, Delta = 1) converged and its
    exact coefficients are proven by the interval proof."""
    assert res.feasible, res.reason
    coeffs, _, sign_ok = exact_coefficients(controller, family, fam.terms, gains, 1.0, fam, res.w)
    proof, _ = prove_certificate(controller, gains, 1.0, fam.terms, coeffs)
    assert sign_ok and proof is not None and proof.proven
