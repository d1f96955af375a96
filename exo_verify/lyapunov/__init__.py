"""Lyapunov verification of 3-STA and DIC gains: public stages with typed results.

The walk of a gains file (``docs/architecture.md``)::

    resolve_deltas -> verify_gains -> (per joint) verify_joint:
        error_system -> necessary condition -> search_certificate -> prove_certificate
        -> bracket_joint (with --bracket: refuted end, then proven end) -> witness (when nothing certified)
    -> GainsReport (exit_status, certificate_entries) -> write_certificate -> check

Stages and results:

* :func:`resolve_deltas` -> :class:`Deltas`: Delta per joint from a number, a list or ``auto``.
* :func:`error_system` -> :class:`ErrorSystem`: the closed loop (14) / (23) of one joint.
* :func:`search_certificate` -> :class:`CertificateSearch`: LP + exchange + dense re-check.
* :func:`prove_certificate` / :func:`prove` -> :class:`ProofResult`: the interval proof, with a
  deterministic :class:`ProofBudget`.
* :func:`largest_delta` -> :class:`LargestDelta` (numerical level).
* :func:`bracket_joint` / :func:`bracket_gains` -> :class:`Bracket`: the largest proven and smallest
  refuted Delta of a joint; :func:`search_witness` -> a divergence :class:`Witness` or none.
* :func:`verify_joint` -> :class:`JointReport`; :func:`verify_gains` -> :class:`GainsReport`.
* :func:`check` -> list of :class:`CheckedJoint`: the independent replay of a certificate's recorded proofs.
* :func:`refute`, :func:`evaluate_paper_conditions`, :func:`family_terms`, :func:`scale_gains`.

Heavy modules (CasADi, cvxpy) are imported on first use.
"""

from __future__ import annotations

_EXPORTS = {
    "resolve_deltas": "deltas", "Deltas": "deltas", "check_range": "deltas", "check_delta": "deltas",
    "error_system": "closed_loop", "ErrorSystem": "closed_loop",
    "search_certificate": "certify", "CertificateSearch": "certify", "prove_certificate": "certify",
    "search_coefficients": "certify", "exact_coefficients": "certify",
    "scaled_coefficients": "certify", "infeasible_states": "certify", "family_infeasible_on": "certify",
    "violated_at_samples": "certify", "search_common_certificate": "certify",
    "prove": "proof", "ProofResult": "proof", "ProofBudget": "proof",
    "largest_delta": "delta_bisection", "LargestDelta": "delta_bisection", "verify_joint": "pipeline",
    "verify_gains": "pipeline", "necessary_condition": "pipeline", "families_for": "candidates",
    "JointReport": "report", "GainsReport": "report", "format_table": "report", "LEVELS": "report",
    "check": "checker", "CheckedJoint": "checker",
    "read_certificate": "certificate", "write_certificate": "certificate",
    "family_terms": "candidates", "refute": "adversarial", "scale_gains": "scaling",
    "bracket_joint": "bracket", "bracket_gains": "bracket", "Bracket": "bracket",
    "search_witness": "witness_search", "Witness": "witness_search",
}


def __getattr__(name):  # lazy: keep `import exo_verify.lyapunov` cheap
    if name == "evaluate_paper_conditions":
        from .paper_conditions import evaluate
        return evaluate
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(name)


__all__ = sorted([*_EXPORTS, "evaluate_paper_conditions"])
