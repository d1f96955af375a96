"""The paper's conditions: undefined symbols are never reported as passed."""

from exo_verify.lyapunov.paper_conditions import evaluate


def test_dic_conditions_not_evaluable_phi():
    r = evaluate("dic", {"k1": 37.3, "k2": 16.2, "k3": 28.2}, 1.0)
    assert r.status == "not evaluable" and "phi" in r.summary() and r.smallest_margin > 0


def test_3sta_conditions_name_undefined_symbols():
    r = evaluate("3sta", {"k1": 20.1, "k2": 5.5, "k3": 5.2}, 1.0)
    assert r.status in ("not evaluable", "fail")          # never "pass" while a symbol is undefined
    assert any("beta" in s for _, s in r.not_evaluable)


def test_dic_k3_below_delta_fails_evaluable_part():
    r = evaluate("dic", {"k1": 37.3, "k2": 16.2, "k3": 0.5}, 1.0)
    assert r.status == "fail" and r.margins["(27b) k3 > Delta (sqrt defined)"] < 0
