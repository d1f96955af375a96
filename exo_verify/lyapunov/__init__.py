"""Lyapunov verification of 3-STA and DIC gains, per joint.

Public API (everything else is internal):

* :func:`verify_joint`, :func:`verify_gainset` -> :class:`JointReport` (verdict, what it
  rests on, coefficients, largest certifiable Delta); :func:`format_table`.
* :func:`family_terms` - the candidate families ("paper", "gf4", "gf5", "gf6").
* :func:`evaluate_paper_conditions` - the paper's conditions (17)-(19) / (26)-(28).
* :func:`refute` - adversarial simulation of the scalar error system.
* :func:`scale_gains` - the exact homogeneity scaling law.

Heavy modules (CasADi, cvxpy) are imported on first use.
"""

from __future__ import annotations


def __getattr__(name):  # lazy: keep `import exo_verify.lyapunov` cheap
    if name in ("verify_joint", "verify_gainset", "format_table", "JointReport", "LEVELS"):
        from . import verify
        return getattr(verify, name)
    if name == "family_terms":
        from .candidates import family_terms
        return family_terms
    if name == "evaluate_paper_conditions":
        from .paper_conditions import evaluate
        return evaluate
    if name == "refute":
        from .refute import refute
        return refute
    if name == "scale_gains":
        from .scaling import scale_gains
        return scale_gains
    raise AttributeError(name)


__all__ = ["verify_joint", "verify_gainset", "format_table", "JointReport", "LEVELS", "family_terms",
           "evaluate_paper_conditions", "refute", "scale_gains"]
