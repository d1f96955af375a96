"""The UR5 of examples/robots from model to firmware: the main job, ``bracket``, ``simulate``,
``codegen`` (the controller and the model compiled with the strict flags) and ``report``, each through
the command line (slow: 16 s on an idle 2-core machine, 24 s at load 3.5).

``simulate`` and ``codegen`` use the shipped ``examples/gains/ur5_dic.yaml``.  Its proofs take about
a minute and a half (docs/howto-own-robot.md), so the main job and ``bracket`` here run on gains of
the same robot and Delta that prove in a second per joint: the normalised set (37.3, 16.2, 28.2),
proven at Delta = 1 with gf5, scaled per joint to the shipped file's Delta by the exact homogeneity
law (exo_verify.lyapunov.scaling), with the shipped file's robot record.  ``report`` synthesises its
own gains with cheap options (gf5, numeric, 1 s of tracking).
"""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from exo_verify.cli.main import main
from exo_verify.lyapunov.scaling import scale_gains
from exo_verify.symbolic_model.codegen import STRICT_FLAGS

pytest.importorskip("yourdfpy")

ROOT = Path(__file__).resolve().parents[1]
UR5 = str(ROOT / "examples" / "robots" / "ur5.urdf")
GAINS = ROOT / "examples" / "gains" / "ur5_dic.yaml"
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint"]
COMFORTABLE = {"k1": 37.3, "k2": 16.2, "k3": 28.2}   # at Delta = 1 (tests/test_cli_verify.py's GOOD)


def _run(capsys, argv):
    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def _comfortable_gains(tmp_path) -> Path:
    shipped = yaml.safe_load(GAINS.read_text())
    per_joint = [scale_gains("dic", COMFORTABLE, d) for d in shipped["delta"]]
    data = {"controller": "dic", "delta": shipped["delta"], "robot": shipped["robot"],
            "gains": {k: [g[k] for g in per_joint] for k in ("k1", "k2", "k3")}}
    path = tmp_path / "ur5_comfortable.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.slow
def test_ur5_from_model_to_firmware(tmp_path, capsys):
    gains = _comfortable_gains(tmp_path)
    cert = tmp_path / "ur5.certificate.json"

    # the main job: every joint proven at the Delta of the shipped file, certificate with the UR5's record
    status, out, err = _run(capsys, ["--controller", "dic", "--gains", str(gains), "--robot", UR5, "--family", "gf5",
                                     "--json", "--certificate", str(cert)])
    rep = json.loads(out)
    assert status == 0, err
    assert [j["verdict"] for j in rep["joints"]] == ["proven"] * 6
    assert json.loads(cert.read_text())["robot"]["name"] == "ur5"

    # bracket of one joint: the proven end at or above the Delta the joint was verified at
    status, out, err = _run(capsys, ["bracket", "--controller", "dic", "--gains", str(gains), "--robot", UR5,
                                     "--joints", "6", "--family", "gf5", "--json"])
    assert status == 0, err
    (bracket,) = json.loads(out)["joints"]
    assert bracket["joint"] == 6 and bracket["delta_asked"] == yaml.safe_load(GAINS.read_text())["delta"][5]
    assert bracket["bracket"]["proven"] >= bracket["delta_asked"] and bracket["place"].startswith("inside the proven")

    # simulate the shipped gains (nominal plant, 1 s)
    status, out, err = _run(capsys, ["simulate", "--controller", "dic", "--gains", str(GAINS), "--robot", UR5,
                                     "--duration", "1", "--plant", "nominal", "--json", "--no-progress"])
    assert status == 0, err
    sim = json.loads(out)
    assert "ur5" in json.dumps(sim) and np.all(np.isfinite(sim_rmse(sim)))

    # codegen of the shipped gains' controller and the model; the example loop compiled strictly and run
    gen = tmp_path / "gen"
    status, out, err = _run(capsys, ["codegen", "--robot", UR5, "--controller", "dic", "--gains", str(GAINS),
                                     "--out", str(gen)])
    assert status == 0, err
    exe = tmp_path / "controller_example"
    subprocess.run(["gcc", *STRICT_FLAGS, str(gen / "controller_main.c"), str(gen / "exo_controller.c"),
                    str(gen / "exo_model.c"), "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    lines = subprocess.run([str(exe), "200"], check=True, capture_output=True, text=True).stdout.splitlines()
    rows = [[float(v) for v in line.split()[3:]] for line in lines if line.startswith("t ")]
    assert rows and all(len(r) == 6 and np.all(np.isfinite(r)) for r in rows)

    # report: synthesis, verdicts and tracking on the UR5 at the shipped file's Delta
    delta = ",".join(repr(d) for d in yaml.safe_load(GAINS.read_text())["delta"])
    status, out, err = _run(capsys, ["report", "--controller", "dic", "--robot", UR5, "--delta", delta,
                                     "--family", "gf5", "--require", "numeric", "--duration", "1",
                                     "--out", str(tmp_path / "report"), "--no-progress"])
    assert status == 0, err
    md = (tmp_path / "report" / "report.md").read_text()
    assert "robot 'ur5'" in md and "| 6 (wrist_3_joint) | synthesised |" in md and "paper Table 1 |" not in md


def sim_rmse(sim) -> list:
    """Every RMSE the simulate JSON reports."""
    found = []

    def walk(x, key=""):
        if isinstance(x, dict):
            for k, v in x.items():
                walk(v, k)
        elif isinstance(x, list):
            for v in x:
                walk(v, key)
        elif "rmse" in key.lower() and isinstance(x, (int, float)):
            found.append(x)
    walk(sim)
    assert found, sim
    return found
