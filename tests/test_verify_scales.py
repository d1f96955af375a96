"""Verdicts at scales far from Delta = 1: no fake refutation, exact scaling, monotonicity, stable margins."""

import pytest

from exo_verify.lyapunov import verify_joint
from exo_verify.lyapunov.scaling import scale_gains


def test_small_delta_does_not_fake_a_refutation():
    """Paper DIC joint 2 at Delta = 0.01: the adversarial simulation must not blow up numerically."""
    rep = verify_joint("dic", {"k1": 23.2, "k2": 3.2, "k3": 24.8}, 0.01, family="gf4", bisect=False, paper=False)
    assert rep.verdict != "refuted", rep.rests_on


@pytest.mark.parametrize("L", [0.01, 100.0])
def test_scaling_law_holds_far_from_delta_one(L):
    """A set proven at Delta = 1, scaled by the exact law, is proven at L * Delta (no coefficient rounds away)."""
    base = {"k1": 3.2, "k2": 2.4, "k3": 1.5}
    assert verify_joint("dic", base, 1.0, family="gf6", bisect=False, paper=False).verdict == "proven"
    rep = verify_joint("dic", scale_gains("dic", base, L), L, family="gf6", bisect=False, paper=False)
    assert rep.verdict == "proven", rep.rests_on
    assert all(c != 0 for c in rep.coefficients)


def test_certification_is_monotone_in_delta():
    """Paper 3-STA joint 4 is proven at Delta = 1, so it is at Delta = 0.01 as well."""
    g = {"k1": 20.1, "k2": 5.5, "k3": 5.2}
    assert verify_joint("3sta", g, 1.0, family="gf5", bisect=False, paper=False).verdict == "proven"
    assert verify_joint("3sta", g, 0.01, family="gf5", bisect=False, paper=False).verdict == "proven"


def test_proof_margins_do_not_collapse_with_delta():
    """The proof runs on the section scaled by Delta, so a scaled set keeps a margin of the same size."""
    base = {"k1": 3.2, "k2": 2.4, "k3": 1.5}
    m1 = verify_joint("dic", base, 1.0, family="gf6", bisect=False, paper=False).proof.margin
    m100 = verify_joint("dic", scale_gains("dic", base, 100.0), 100.0, family="gf6", bisect=False,
                        paper=False).proof.margin
    assert m1 > 0 and m100 >= m1  # on the unit cube the second margin had been ~1e-15
