"""``exo-verify model --latex``: the SymPy polynomial forms equal the CasADi model."""

import numpy as np
import pytest

from exo_verify.cli.main import main
from exo_verify.symbolic_model.latex import evaluate, sympy_model


@pytest.mark.slow
def test_sympy_forms_match_casadi(default_model):
    M, C, G, ring = sympy_model(default_model.robot)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q, dq = rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5)
        Mc, Cc, Gc = (np.array(x) for x in (default_model.M(q), default_model.C(q, dq), default_model.G(q)))
        for i in range(5):
            assert abs(evaluate(G[i], ring, q) - Gc[i, 0]) < 1e-9
            for j in range(5):
                assert abs(evaluate(M[i][j], ring, q) - Mc[i, j]) < 1e-9
                assert abs(evaluate(C[i][j], ring, q, dq) - Cc[i, j]) < 1e-9


def test_latex_command_on_a_small_arm(tmp_path, capsys):
    (tmp_path / "arm.yaml").write_text("""
name: pendulum
gravity: [0, -9.81, 0]
convention: dh
links:
  - {name: l1, dh: {a: 1.0, alpha: 0, d: 0, offset: 0}, mass: 2.0, com: [-0.5, 0, 0],
     inertia: [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.25]], limits: [-3, 3],
     uncertainty: {mass: 0, com: 0, inertia: 0}}
""")
    assert main(["model", "--latex", "--robot", str(tmp_path / "arm.yaml")]) == 0
    out = capsys.readouterr().out
    # pendulum: M = m lc^2 + Izz = 2*0.25 + 0.25 = 0.75, G = m g lc cos q = 9.81 c_1
    assert "M_{11} = 0.75" in out
    assert "G_{1} = 9.81 c_{1}" in out
    assert "C_{11} = 0" in out
