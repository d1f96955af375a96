"""Candidate families and the exact monomial expansion of V-dot."""

from fractions import Fraction as Fr

import numpy as np
import pytest

from exo_verify.lyapunov import candidates as C
from exo_verify.lyapunov.search.constraints import nullspace, singular_constraints
from exo_verify.lyapunov.vdot import term_vdots

GAINS = {"dic": {"k1": 28.5, "k2": 20.2, "k3": 25.3}, "3sta": {"k1": 5.5, "k2": 1.7, "k3": 10.2}}


@pytest.mark.parametrize("controller", ["dic", "3sta"])
@pytest.mark.parametrize("family", ["paper", "gf4", "gf5", "gf6"])
def test_terms_homogeneous_even_admissible(controller, family):
    terms = C.family_terms(controller, family)
    degree = 4 if family == "paper" else int(family[2:])
    assert terms and all(t.degree == degree for t in terms)
    assert len(set(terms)) == len(terms)
    for t in terms:
        assert sum(k == "sgn" for k in t.kinds) % 2 == 0          # V(-z) = V(z)
        for j, (p, k) in enumerate(zip(t.powers, t.kinds)):
            if p == 0:
                assert k == "abs"
            elif p == 1:
                assert k == "sgn"                                 # |x| is not C^1
            elif p < 1:
                assert controller == "3sta" and j == 0 and p == Fr(2, 3)


def test_paper_families_are_inside_gf4():
    for c in ("dic", "3sta"):
        assert set(C.paper_terms(c)) <= set(C.family_terms(c, "gf4"))


@pytest.mark.parametrize("controller", ["dic", "3sta"])
@pytest.mark.parametrize("family", ["paper", "gf5"])
def test_monomial_expansion_matches_casadi_vdot(controller, family):
    """The exact expansion used for the singular constraints equals the CasADi V-dot,
    which is derived from the controllers' law (an independent code path)."""
    terms = C.family_terms(controller, family)
    g = GAINS[controller]
    k = [g["k1"], g["k2"], g["k3"]]
    vf = C.vdot_function(controller, terms)
    vdots = term_vdots(controller, terms, {n: Fr(v) for n, v in g.items()})
    rng = np.random.default_rng(3)
    for _ in range(25):
        z = rng.normal(size=3)
        w = rng.normal(size=len(terms))
        s, d = rng.choice([-1.0, 1.0]), rng.normal()
        a = float(vf(z, w, k, s, d))
        b = sum(w[i] * p.evaluate([*z, s, d]) for i, p in enumerate(vdots))
        assert a == pytest.approx(b, rel=1e-9, abs=1e-9)


def test_singular_constraints_exact_nullspace():
    terms = C.family_terms("3sta", "gf6")
    g = {n: Fr(v) for n, v in GAINS["3sta"].items()}
    eq, keys = singular_constraints("3sta", terms, g)
    assert eq and all(any(q < 0 for q in key[:3]) for key in keys)
    for b in nullspace(eq, len(terms)):
        assert all(sum(r[i] * b[i] for i in range(len(terms))) == 0 for r in eq)   # exact


def test_dic_has_no_singular_terms():
    terms = C.family_terms("dic", "gf6")
    eq, keys = singular_constraints("dic", terms, {n: Fr(v) for n, v in GAINS["dic"].items()})
    assert eq == [] and keys == []
