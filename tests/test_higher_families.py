"""The degree-7 and degree-8 families gf7 / gf8: their terms (counted independently, all even) and a
certificate of each that the interval prover proves and the independent checker accepts.

DIC joint 1 of Table 1 (k3 = 2.02 close to the necessary bound k3 > Delta = 1) is certified by
no family up to gf6 at any Delta, but by gf7 (and gf8).
"""

from fractions import Fraction as F
from itertools import product

import casadi as ca
import numpy as np
import pytest

from exo_verify.cli.main import main
from exo_verify.lyapunov import candidates as C
from exo_verify.lyapunov.certificate import write_certificate
from exo_verify.lyapunov.certify import search_coefficients
from exo_verify.lyapunov.pipeline import verify_joint
from exo_verify.lyapunov.search.lp import column_scales

#: counted by hand from the rule below (DIC, 3-STA), for M = 4 ... 8
EXPECTED = {"dic": {4: 6, 5: 10, 6: 15, 7: 24, 8: 36}, "3sta": {4: 9, 5: 15, 6: 23, 7: 36, 8: 52}}


def _independent_terms(controller, degree):
    """Every (powers, kinds) with 3 p1 + 2 p2 + p3 = degree, each factor |x|^p or sgn(x)|x|^p admitted
    when V stays C^1 in it (p = 0 abs only, p = 1 sgn only, p > 1 both, 3-STA's e1^(2/3) both) and an
    even number of sgn factors; enumerated over the powers directly, not via candidates."""
    out = set()
    p1s = [F(a, 3) for a in range(3 * degree + 1) if F(a, 3) * 3 <= degree]
    for p1 in p1s:
        for b in range(2 * degree + 1):
            p2 = F(b, 2)
            p3 = degree - 3 * p1 - 2 * p2
            if p3 < 0 or p3.denominator != 1:
                continue
            powers = (p1, p2, p3)
            for kinds in product(("abs", "sgn"), repeat=3):
                ok = True
                for j, (p, k) in enumerate(zip(powers, kinds)):
                    special = controller == "3sta" and j == 0 and p == F(2, 3)
                    if p == 0:
                        ok &= k == "abs"
                    elif p < 1:
                        ok &= special
                    elif p == 1:
                        ok &= k == "sgn"
                if ok and kinds.count("sgn") % 2 == 0:
                    out.add((powers, kinds))
    return out


@pytest.mark.parametrize("controller", ["dic", "3sta"])
@pytest.mark.parametrize("degree", [4, 5, 6, 7, 8])
def test_term_count_matches_an_independent_count(controller, degree):
    terms = C.family_terms(controller, f"gf{degree}")
    mine = {(t.powers, t.kinds) for t in terms}
    assert len(terms) == len(mine) == EXPECTED[controller][degree]
    assert mine == _independent_terms(controller, degree)


@pytest.mark.parametrize("controller", ["dic", "3sta"])
@pytest.mark.parametrize("family", ["gf7", "gf8"])
def test_terms_are_even_homogeneous_and_continuous(controller, family):
    terms = C.family_terms(controller, family)
    assert family in C.FAMILIES
    assert all(t.degree == int(family[2:]) for t in terms)
    assert all(sum(k == "sgn" for k in t.kinds) % 2 == 0 for t in terms)
    assert all(not (p == 0 and k == "sgn") for t in terms for p, k in zip(t.powers, t.kinds))
    z = ca.SX.sym("z", 3)
    f = ca.Function("T", [z], [C.terms_expr(terms, z)])
    rng = np.random.default_rng(7)
    for x in rng.normal(size=(20, 3)) * 2:
        a, b = np.array(f(x)).ravel(), np.array(f(-x)).ravel()
        assert np.allclose(a, b, rtol=1e-12, atol=0), "a term is not even: T(-z) != T(z)"


def test_lp_columns_are_normalised():
    """gf8's term columns span ~1e11 at Table 1 gains; the LP sees them scaled to max |V| = 1."""
    fam, res = search_coefficients("dic", "gf8", {"k1": 25.5, "k2": 3.2, "k3": 2.02}, 1.0)
    assert res.feasible and res.t > 1e-3
    from exo_verify.lyapunov.search.family import evaluate_rates
    T, Td, _ = evaluate_rates(fam, res.working, [25.5, 3.2, 2.02])
    c = column_scales(T @ fam.basis, Td @ fam.basis)
    assert c.max() / c.min() > 1e6       # the raw columns are badly scaled ...
    assert np.allclose(np.max(np.abs(T @ fam.basis / c), axis=0), 1.0)   # ... the LP's are not


@pytest.mark.parametrize("controller, gains, family", [
    ("dic", (25.5, 3.2, 2.02), "gf7"),      # DIC joint 1 of Table 1: no family up to gf6 certifies it
    pytest.param("3sta", (5.5, 1.7, 10.2), "gf8", marks=pytest.mark.slow),      # 3-STA joint 1 of Table 1
], ids=["dic-gf7", "3sta-gf8"])
def test_certificate_is_proven_and_passes_the_independent_checker(tmp_path, capsys, controller, gains, family):
    g = dict(zip(("k1", "k2", "k3"), gains))
    rep = verify_joint(controller, g, 1.0, family=family, bisect=False, paper=False, refute_sim=False)
    assert rep.verdict == "proven", rep.rests_on
    assert rep.family == family and len(rep.terms) == EXPECTED[controller][int(family[2:])]
    assert rep.proof.margin > 0
    path = tmp_path / "cert.json"
    write_certificate(path, [{"joint": 1, "controller": controller, "gains": g, "delta": 1.0, "family": family,
                              "terms": rep.terms, "coefficients": rep.coefficients, "proof": rep.proof,
                              "evidence": {}}])
    capsys.readouterr()
    assert main(["check", str(path)]) == 0
    assert family in capsys.readouterr().out


def test_gf6_cannot_certify_dic_joint_1():
    """The reason gf7 is needed: gf6's LP has no positive margin for DIC joint 1 at Delta = 1."""
    _, res = search_coefficients("dic", "gf6", {"k1": 25.5, "k2": 3.2, "k3": 2.02}, 1.0)
    assert not res.feasible


def test_every_family_is_in_auto_or_listed_as_extra():
    from exo_verify.defaults import FAMILIES_EXTRA, FAMILY_ORDER
    assert sorted((*FAMILY_ORDER, *FAMILIES_EXTRA)) == sorted(C.FAMILIES)
    assert not set(FAMILY_ORDER) & set(FAMILIES_EXTRA)
