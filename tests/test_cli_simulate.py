"""``exo-verify simulate``: runs, outputs and one-line errors (exit 2)."""

import csv
import json

import pytest
import yaml
from conftest import EXAMPLES

from exo_verify.cli.main import main
from exo_verify.symbolic_model import load_robot

G3 = str(EXAMPLES / "gains" / "table1_3sta.yaml")
GD = str(EXAMPLES / "gains" / "table1_dic.yaml")


def _run(capsys, *argv):
    code = main(["simulate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_single_controller_json_csv_plots(capsys, tmp_path):
    csv_path = tmp_path / "run.csv"
    code, out, err = _run(capsys, "--controller", "3sta", "--gains", G3, "--duration", "0.5", "--json",
                          "--csv", str(csv_path), "--plot", str(tmp_path / "figs"))
    assert code == 0, err
    data = json.loads(out)
    res = data["results"][0]
    assert res["controller"] == "3sta" and res["scenario"] == "tracking" and len(res["metrics"]) == 5
    assert set(res["metrics"][0]) == {"rmse", "max_tau", "settling_time", "chattering", "energy"}
    assert res["joints"] == load_robot(None).joints_json()       # the shipped robot's joint names
    assert res["metrics"][0]["rmse"] > 0.1   # starts 0.785 rad away
    rows = list(csv.reader(open(csv_path)))
    assert rows[0][:2] == ["t", "q_d1"] and len(rows) == 1 + 501
    for name in ("tracking_q.png", "tracking_errors.png", "tracking_torques.png"):
        assert (tmp_path / "figs" / name).stat().st_size > 1000


def test_all_controllers_tables_with_paper_numbers(capsys, monkeypatch):
    monkeypatch.chdir(EXAMPLES.parent)   # the example gains files are found in ./examples/gains
    code, out, err = _run(capsys, "--controller", "all", "--duration", "0.3", "--plant", "nominal")
    assert code == 0, err
    assert "Table 3" in out and "Table 4" in out and "NTSMC" in out and "DIC" in out
    assert "(1.517)" in out and "(0.2920)" in out and "(47.9)" in out   # the paper's values beside ours


@pytest.mark.slow
def test_rehabilitation_scenario_with_delta_and_monte_carlo(capsys, tmp_path):
    code, out, err = _run(capsys, "--controller", "3sta", "--gains", G3, "--scenario", "shoulder-rotation",
                          "--duration", "0.3", "--delta", "--monte-carlo", "4", "--no-progress",
                          "--plot", str(tmp_path))
    assert code == 0, err
    assert "Estimated Delta" in out and "Monte Carlo" in out and "4 rollouts" in out
    for name in ("shoulder-rotation_q.png", "shoulder-rotation_errors.png", "shoulder-rotation_torques.png",
                 "shoulder-rotation.png"):
        assert (tmp_path / name).exists()


def test_several_gains_files_side_by_side(capsys):
    code, out, err = _run(capsys, "--controller", "all", "--gains", GD, "--gains", G3, "--duration", "0.2", "--json")
    assert code == 0, err
    assert [r["controller"] for r in json.loads(out)["results"]] == ["dic", "3sta"]


def _bad(capsys, *argv):
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    return err


def test_bad_inputs_are_one_line_exit_2(capsys, tmp_path):
    assert "exactly one --gains" in _bad(capsys, "--controller", "dic")
    assert "--controller 3sta was given" in _bad(capsys, "--controller", "3sta", "--gains", GD)
    assert "duration" in _bad(capsys, "--controller", "dic", "--gains", GD, "--duration", "-1")
    assert "scenario" in _bad(capsys, "--controller", "dic", "--gains", GD, "--scenario", "juggling")
    assert "not found" in _bad(capsys, "--controller", "dic", "--gains", str(tmp_path / "nope.yaml"))
    missing = tmp_path / "no" / "dir" / "x.csv"
    assert "does not exist" in _bad(capsys, "--controller", "dic", "--gains", GD, "--csv", str(missing))
    assert not missing.exists()
    assert "band" in _bad(capsys, "--controller", "dic", "--gains", GD, "--band", "0")


def test_gains_file_with_wrong_joint_count(capsys, tmp_path):
    f = tmp_path / "three.yaml"
    f.write_text(yaml.safe_dump({"controller": "dic", "gains": {"k1": [1, 2, 3], "k2": [1, 1, 1], "k3": [1, 1, 1]}}))
    csv_path = tmp_path / "out.csv"
    err = _bad(capsys, "--controller", "dic", "--gains", str(f), "--csv", str(csv_path))
    assert "3 joints" in err and "has 5" in err
    assert not csv_path.exists()


@pytest.mark.parametrize("gains", [
    {"k1": 25.5, "k2": 3.2, "k3": 2.02},                                            # one number per gain
    {"k1": [25.5], "k2": [3.2], "k3": [2.02]},                                      # one-value lists
    {"k1": [25.5, 23.2, 28.5, 37.3, 23.6], "k2": 3.2, "k3": [2.02, 24.8, 25.3, 28.2, 14.7]},   # lists and a number
], ids=["numbers", "one-value-lists", "mixed"])
def test_delta_table_for_every_gains_form(gains, tmp_path, capsys):
    """`simulate --delta` prints k3 beside the estimated Delta of every joint, whatever form the gains take."""
    f = tmp_path / "g.yaml"
    f.write_text(yaml.safe_dump({"controller": "dic", "delta": 1.0, "gains": gains}))
    code, out, err = _run(capsys, "--controller", "dic", "--gains", str(f), "--delta", "--duration", "0.2",
                          "--no-progress")
    assert code == 0, err
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit() and len(line.split()) == 4]
    k3 = gains["k3"] if isinstance(gains["k3"], list) and len(gains["k3"]) == 5 else [float(
        gains["k3"][0] if isinstance(gains["k3"], list) else gains["k3"])] * 5
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4, 5]
    assert [r[3] for r in rows] == load_robot(None).joint_names
    assert [float(r[2]) for r in rows] == pytest.approx(k3, rel=1e-3)
