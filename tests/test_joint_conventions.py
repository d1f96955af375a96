"""The general joint model: standard DH, modified DH (Craig) and their exact conversion."""

import copy

import numpy as np
import pytest
import yaml
from conftest import EXAMPLES
from robot_compare import compare

from exo_verify.symbolic_model import build_model
from exo_verify.symbolic_model.interval_eval import IntervalFunction

TOL = 1e-9


def _rx(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def dh_to_mdh(data: dict) -> dict:
    """The same robot in modified DH: Craig's row i is (a_{i-1}, alpha_{i-1}, d_i, offset_i) and
    DH frame i = MDH frame i * Tx(a_i) Rx(alpha_i), so COM and inertia move by that transform."""
    out = copy.deepcopy(data)
    out["convention"] = "mdh"
    prev_a, prev_alpha = 0.0, 0.0
    for raw, link in zip(data["links"], out["links"]):
        a, alpha = raw["dh"]["a"], raw["dh"]["alpha"]
        link["dh"] = {"a": prev_a, "alpha": prev_alpha, "d": raw["dh"]["d"], "offset": raw["dh"]["offset"]}
        R = _rx(alpha)
        link["com"] = (np.array([a, 0.0, 0.0]) + R @ np.array(raw["com"], float)).tolist()
        link["inertia"] = (R @ np.array(raw["inertia"], float) @ R.T).tolist()
        prev_a, prev_alpha = a, alpha
    return out


@pytest.fixture(scope="module")
def mdh_pair(tmp_path_factory):
    data = yaml.safe_load((EXAMPLES / "robots" / "asymmetric5.yaml").read_text())
    path = tmp_path_factory.mktemp("mdh") / "asymmetric5_mdh.yaml"
    path.write_text(yaml.safe_dump(dh_to_mdh(data)))
    return build_model(str(EXAMPLES / "robots" / "asymmetric5.yaml")), build_model(str(path))


def test_mdh_robot_equals_its_dh_twin(mdh_pair):
    dh, mdh = mdh_pair
    assert mdh.robot.convention == "mdh"
    rng = np.random.default_rng(11)
    for _ in range(200):
        q, dq = rng.uniform(-np.pi, np.pi, 5), rng.uniform(-2, 2, 5)
        for a, b in ((dh.M(q), mdh.M(q)), (dh.C(q, dq), mdh.C(q, dq)), (dh.G(q), mdh.G(q))):
            a, b = np.array(a), np.array(b)
            assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(a).max())


def test_mdh_against_pinocchio_at_1000_states(mdh_pair):
    pytest.importorskip("pinocchio")
    from pinocchio_reference import PinocchioReference

    worst = compare(mdh_pair[1], PinocchioReference(mdh_pair[1].robot), 1000, seed=12)
    assert max(worst.values()) < TOL, worst


def test_mdh_matches_lagrange_reference(mdh_pair):
    model = mdh_pair[1]
    rng = np.random.default_rng(13)
    for _ in range(20):
        q, dq = rng.uniform(-3, 3, 5), rng.uniform(-2, 2, 5)
        assert np.abs(np.array(model.M(q)) - np.array(model.reference["M"](q, model.p_nominal))).max() < 1e-10
        assert np.abs(np.array(model.G(q)) - np.array(model.reference["G"](q, model.p_nominal))).max() < 1e-10
        assert np.abs(np.array(model.C(q, dq)) - np.array(model.reference["C"](q, dq, model.p_nominal))).max() < 1e-10


def test_interval_enclosure_works_for_mdh(mdh_pair):
    """The interval walker encloses M of the general joint model on a box."""
    model = mdh_pair[1]
    f = IntervalFunction(model.M)
    lo, hi = np.full(5, 0.1), np.full(5, 0.2)
    (m_lo, m_hi), = f((lo, hi))
    rng = np.random.default_rng(14)
    for q in rng.uniform(lo, hi, (50, 5)):
        M = np.array(model.M(q))
        assert np.all(m_lo[0] <= M) and np.all(M <= m_hi[0])


def test_latex_form_refuses_modified_dh(mdh_pair, capsys):
    from exo_verify.cli.main import main
    from exo_verify.errors import InputError
    from exo_verify.symbolic_model.latex import latex_entries

    with pytest.raises(InputError, match="the LaTeX form supports standard DH robot files only"):
        latex_entries(mdh_pair[1].robot)
    assert main(["model", "--latex", "--robot", mdh_pair[1].robot.source]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and mdh_pair[1].robot.source in err[0] and "standard DH" in err[0]
