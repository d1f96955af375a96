"""Sampled-data accuracy (``exo-verify simulate --accuracy``): the measurement, its fit, JSON and bad input.

The well-tuned set: DIC with Levant-scaled gains k1 = 19 L^(2/3), k2 = 10 L^(1/2), k3 = 2.3 L, L_j the
Delta of the tracking scenario with compensation (docs/simulation.md, "The Delta this robot produces"), on the
exact plant with compensation.  Measured (3 periods of the scenario, RK4 x2): every joint settles, the
e1 exponents are 2.95-3.02 and the e2 exponents 1.99-2.01 (theory: 3 and 2); the paper's DIC set, on
the same loop, has joint 2 still converging in the check window and joints 1, 3-5 not in their
sliding mode (exponents within 0.1 of 0).
"""

import json
import math

import numpy as np
import pytest
import yaml
from conftest import EXAMPLES

from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.gains import GainSet
from exo_verify.paper import paper_gainset
from exo_verify.simulate.accuracy import fit_power_law, sampled_accuracy, steady_errors
from exo_verify.simulate.loop import LoopOptions, Rollout

#: the module fixtures are computed once: every test of this module runs on one xdist worker
pytestmark = pytest.mark.xdist_group("simulate_accuracy")

DELTA_COMPENSATED = np.array([22.1, 15.8, 152.7, 66.2, 213.2])   # rad/s^3, docs/simulation.md
PERIODS = (1e-3, 5e-4, 2.5e-4)
DURATION = 6 * math.pi            # 3 periods of 'tracking': the shortest run the measurement accepts
OPTIONS = LoopOptions(substeps=2, compensation=True)


def _scaled_dic() -> GainSet:
    L = DELTA_COMPENSATED
    return GainSet("dic", {"k1": 19 * L ** (2 / 3), "k2": 10 * L ** 0.5, "k3": 2.3 * L}, None, "scaled DIC")


@pytest.fixture(scope="module")
def well_tuned(default_model):
    return sampled_accuracy(_scaled_dic(), "tracking", default_model, PERIODS, DURATION, None, OPTIONS, "nominal")


@pytest.fixture(scope="module")
def paper_dic(default_model, well_tuned):   # after well_tuned: reuses its compiled rollouts
    return sampled_accuracy(paper_gainset("dic"), "tracking", default_model, PERIODS, DURATION, None, OPTIONS,
                            "nominal", check_integration=False)


def test_fit_recovers_an_exact_power_law_and_reports_the_residual():
    h = np.array([1e-3, 5e-4, 2.5e-4])
    f = fit_power_law(h, 7.0 * h ** 3)
    assert f["exponent"] == pytest.approx(3.0, abs=1e-9) and f["prefactor"] == pytest.approx(7.0, rel=1e-6)
    assert f["rms_log10_residual"] < 1e-9
    assert fit_power_law(h, h ** 2 * np.array([1.0, 2.0, 1.0]))["rms_log10_residual"] > 0.05


def _rollout(t, e):
    z = np.zeros_like(e)
    return Rollout(t, e, z + 1e-3, z, z[:-1], z, z, "dic", "tracking")


def test_settled_means_stationary_over_the_last_two_periods():
    t = np.arange(0, 3.0 + 1e-9, 1e-3)
    ripple = 1e-4 * (1.2 + np.sin(2 * np.pi * t))[:, None]
    decaying = ripple * np.exp(-t)[:, None] * 100       # factor e = 2.7 per period: still settling
    e1, _, ok, variation = steady_errors(_rollout(t, np.hstack([ripple, decaying])), 2.0, 1.0)
    assert ok.tolist() == [True, False]
    assert e1[0] == pytest.approx(2.2e-4, rel=1e-6) and variation[0] < 1e-6 and variation[1] > 1.5
    _, _, ok, _ = steady_errors(_rollout(t, np.full((len(t), 1), np.nan)), 2.0, 1.0)
    assert ok.tolist() == [False]


@pytest.mark.slow
def test_well_tuned_set_on_the_exact_plant_scales_like_the_theory(well_tuned):
    m = well_tuned.measurement
    assert m.settled.all()
    assert np.all(np.diff(m.e1, axis=0) < 0) and np.all(np.diff(m.e2, axis=0) < 0)   # better at every smaller h
    p1 = np.array([f["e1"]["exponent"] for f in well_tuned.fits])
    p2 = np.array([f["e2"]["exponent"] for f in well_tuned.fits])
    assert np.all(p1 > 2.7) and np.all(p1 < 3.3), p1          # measured 2.95-3.02
    assert np.all(p2 > 1.7) and np.all(p2 < 2.3), p2          # measured 1.99-2.01
    assert np.all(well_tuned.ratios("e1") > 6) and np.all(well_tuned.ratios("e2") > 3.5)
    ic = well_tuned.integration
    assert not ic["material"] and ic["max_exponent_change"] < 0.05 and ic["against"].startswith("RK4 x1")


@pytest.mark.slow
def test_paper_dic_gains_report_unsettled_and_unscaled_joints_without_fitting_them(paper_dic):
    assert paper_dic.fits[1] is None and not paper_dic.measurement.settled[:, 1].any()
    assert "not settled" in paper_dic.note(1)
    for j in (0, 2, 3, 4):
        assert abs(paper_dic.fits[j]["e1"]["exponent"]) < 0.5
        assert "does not shrink with h" in paper_dic.note(j)
    text = paper_dic.format_table()
    assert "h^3" in text and "h^2" in text and "not fitted" in text and "integration check: not run" in text


@pytest.mark.slow
def test_json_shape(well_tuned):
    data = json.loads(json.dumps(well_tuned.to_json(), allow_nan=False))
    assert data["periods"] == list(PERIODS) and data["theory"]["e1_exponent"] == 3
    assert data["steady"]["window"] == pytest.approx([4 * math.pi, 6 * math.pi])
    joint = data["joints"][0]
    assert len(joint["e1"]) == len(joint["e2"]) == 3 and len(joint["ratios_e1"]) == 2
    assert set(joint["fit"]) == {"e1", "e2"} and set(joint["fit"]["e1"]) == {"exponent", "prefactor",
                                                                             "rms_log10_residual"}
    assert "RK4 x2" in data["loop"] and "exact model" in data["plant"]


def test_library_refuses_ntsmc_and_too_short_runs(default_model):
    with pytest.raises(InputError, match="not a third-order"):
        sampled_accuracy(paper_gainset("ntsmc"), model=default_model)
    with pytest.raises(InputError, match="too short to settle"):
        sampled_accuracy(_scaled_dic(), model=default_model, duration=10.0)
    with pytest.raises(InputError, match="two different"):
        sampled_accuracy(_scaled_dic(), model=default_model, periods=(1e-3, 1e-3))


def _cli(capsys, *argv):
    code = main(["simulate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_cli_accuracy_json_and_ntsmc_skipped(capsys, tmp_path, monkeypatch, default_model, well_tuned):
    # the session's model, so that the CLI reuses the rollouts the fixture compiled (same numbers, 8 s less)
    monkeypatch.setattr("exo_verify.symbolic_model.build_model", lambda path=None: default_model)
    gains = tmp_path / "scaled_dic.yaml"
    values = {k: v.tolist() for k, v in _scaled_dic().gains.items()}
    gains.write_text(yaml.safe_dump({"controller": "dic", "gains": values}))
    common = ["--accuracy", "--plant", "nominal", "--compensation", "--duration", str(DURATION), "--substeps", "2",
              "--sample-periods", "1e-3", "5e-4"]
    code, out, err = _cli(capsys, "--controller", "dic", "--gains", str(gains), "--json", *common)
    assert code == 0, err
    res = json.loads(out)["accuracy"]
    assert len(res) == 1 and res[0]["periods"] == [1e-3, 5e-4] and len(res[0]["joints"]) == 5
    assert res[0]["joints"][0]["e1"] == pytest.approx(well_tuned.to_json()["joints"][0]["e1"][:2], rel=1e-9)
    ntsmc = str(EXAMPLES / "gains" / "table2_ntsmc.yaml")
    code, out, err = _cli(capsys, "--controller", "all", "--gains", str(gains), "--gains", ntsmc, "--no-progress",
                          *common)
    assert code == 0, err
    assert "sampled-data accuracy" in out and "NTSMC skipped" in out and out.count("steady |e1| (rad") == 1


def _bad(capsys, *argv):
    code, out, err = _cli(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_cli_bad_input_is_one_line_exit_2(capsys):
    gd = str(EXAMPLES / "gains" / "table1_dic.yaml")
    nt = str(EXAMPLES / "gains" / "table2_ntsmc.yaml")
    assert "too short to settle" in _bad(capsys, "--controller", "dic", "--gains", gd, "--accuracy", "--duration", "10")
    assert "not a third-order" in _bad(capsys, "--controller", "ntsmc", "--gains", nt, "--accuracy")
    assert "invalid choice" in _bad(capsys, "--controller", "smc", "--gains", gd, "--accuracy")
    assert "cannot be combined" in _bad(capsys, "--controller", "dic", "--gains", gd, "--accuracy", "--csv", "x.csv")
    assert "two different" in _bad(capsys, "--controller", "dic", "--gains", gd, "--accuracy",
                                   "--sample-periods", "1e-3")
    assert "needs --accuracy" in _bad(capsys, "--controller", "dic", "--gains", gd, "--sample-periods", "1e-3", "5e-4")
    assert "--substeps 2 or more" in _bad(capsys, "--controller", "dic", "--gains", gd, "--accuracy", "--substeps", "1")
