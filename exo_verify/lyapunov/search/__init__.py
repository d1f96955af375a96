"""The direct search for Lyapunov coefficients: sampled LP plus exchange loop (evidence, not proof).

Modules: :mod:`.sampling` (points of the homogeneous unit cube), :mod:`.constraints` (exact
singular-term equalities), :mod:`.family` (a family prepared for one gain set), :mod:`.lp`
(cvxpy + Clarabel), :mod:`.exchange` (the cutting-plane loop with IPOPT refinement),
:mod:`.recheck` (the independent dense re-check).

Everything here is about one joint: gains k = (k1, k2, k3) and a bound Delta on |d f/dt|.
Callers normally pass gains normalised to Delta = 1 by the exact scaling law
(:mod:`exo_verify.lyapunov.scaling`), which keeps the coefficient sizes balanced.
"""

from .exchange import SearchResult, search
from .family import Family, prepare_family
from .recheck import DenseCheck, dense_check

__all__ = ["DenseCheck", "Family", "SearchResult", "dense_check", "prepare_family", "search"]
