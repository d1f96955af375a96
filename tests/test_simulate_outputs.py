"""Outputs that say what ran: the torque law of each controller, the initial state of each scenario,
figure names by scenario, and the wording of the paper-conditions cell."""

import json

import casadi as ca
import numpy as np
import pytest
from conftest import EXAMPLES

from exo_verify.cli.main import main
from exo_verify.controllers import get_law
from exo_verify.gains import load_gains
from exo_verify.simulate.loop import LoopOptions, simulate
from exo_verify.simulate.plots import figure_names
from exo_verify.simulate.scenarios import SCENARIOS, TABLE5_RAD, get_scenario

GAINS = {"3sta": EXAMPLES / "gains" / "table1_3sta.yaml", "dic": EXAMPLES / "gains" / "table1_dic.yaml",
         "ntsmc": EXAMPLES / "gains" / "table2_ntsmc.yaml"}
COMPUTED = "computed torque tau = M_nom(q) (ddq_d + u) + C_nom(q, dq) dq + G_nom(q)"


def _run(capsys, *argv):
    code = main(["simulate", *argv])
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


# --- 1. the loop line names the torque law each controller runs ---------------------------------

def test_loop_line_names_the_computed_torque_for_ntsmc():
    line = LoopOptions().describe("ntsmc")
    assert f"torque of NTSMC: {COMPUTED}" in line and "eq. 7" not in line
    assert "changes nothing" in LoopOptions(compensation=True).describe("ntsmc")
    assert "torque of DIC: tau = M_nom(q) u (eq. 7)" in LoopOptions().describe("dic")
    assert "C_nom(q, dq) dq + G_nom(q)" in LoopOptions(compensation=True).describe("3sta")
    both = LoopOptions().describe(["3sta", "dic", "ntsmc"])
    assert "torque of 3-STA and DIC: tau = M_nom(q) u (eq. 7); torque of NTSMC: " + COMPUTED in both


@pytest.mark.parametrize("controller", ["dic", "ntsmc"])
def test_the_applied_torque_is_the_described_law(default_model, controller):
    """Recompute tau_k from the state and the printed law: M_nom(q)(ddq_d + u) + C dq + G for NTSMC,
    M_nom(q) u for DIC (no compensation), on a perturbed plant so that the plant is not the nominal model."""
    model = default_model
    sc = get_scenario("tracking")
    gains = load_gains(GAINS[controller]).gains
    p = model.sample_parameters(np.random.default_rng(2), 1)[0]
    r = simulate(model, sc, controller, gains, p, duration=0.05)
    law = get_law(controller)
    n = model.n
    k = {name: ca.DM(np.broadcast_to(np.asarray(v, float), (n,))) for name, v in gains.items()}
    _, _, ddq_d = sc.evaluate(r.t)
    for i in (0, 17, 49):
        q, dq = ca.DM(r.q[i]), ca.DM(r.dq[i])
        u, _ = law.control(q - ca.DM(r.q_d[i]), dq - ca.DM(r.dq_d[i]), ca.DM(r.L[i]), k)
        M = model.M(q)
        if controller == "ntsmc":
            want = M @ (u + ca.DM(ddq_d[i])) + model.inverse_dynamics(q, dq, ca.DM.zeros(n))
        else:
            want = M @ u
        np.testing.assert_allclose(r.tau[i], np.asarray(want).ravel(), rtol=1e-9, atol=1e-9)


def test_ntsmc_json_loop_and_monte_carlo_header(capsys):
    out = _run(capsys, "--controller", "ntsmc", "--gains", str(GAINS["ntsmc"]), "--duration", "0.05", "--json",
               "--monte-carlo", "2", "--no-progress")
    data = json.loads(out)
    assert COMPUTED in data["results"][0]["loop"] and "eq. 7" not in data["results"][0]["loop"]
    assert COMPUTED in data["monte_carlo"][0]["description"]
    text = _run(capsys, "--controller", "ntsmc", "--gains", str(GAINS["ntsmc"]), "--duration", "0.05")
    assert COMPUTED in text and "M_nom u (eq. 7)" not in text


# --- 2. every scenario starts inside Table 5, on its trajectory or with its stated error ----------

@pytest.mark.parametrize("name", ["shoulder-rotation", "reaching"])
def test_exercises_start_on_their_trajectory_inside_table5(name):
    sc = get_scenario(name)
    q_d, dq_d, _ = (np.asarray(v).ravel() for v in sc.desired(0.0))
    np.testing.assert_array_equal(sc.q0, q_d)
    np.testing.assert_array_equal(sc.dq0, dq_d)
    assert np.all(sc.q0 >= TABLE5_RAD[:, 0]) and np.all(sc.q0 <= TABLE5_RAD[:, 1])
    e, de = sc.initial_error()
    assert not np.any(e) and not np.any(de)
    assert sc.initial_text().startswith("initial state on the trajectory: q(0) = q_d(0) = [")
    if name == "reaching":
        assert sc.q0[3] == pytest.approx(np.pi / 2)          # the elbow starts at 90 deg (docs/simulation.md)
        assert "[10, 10, 0, 90, 0] deg" in sc.initial_text()


@pytest.mark.parametrize("name", SCENARIOS)
def test_initial_state_equals_trajectory_plus_stated_error(name):
    sc = get_scenario(name)
    q_d, dq_d, _ = (np.asarray(v).ravel() for v in sc.desired(0.0))
    e, de = sc.initial_error()
    np.testing.assert_allclose(sc.q0, q_d + e, atol=1e-15)
    np.testing.assert_allclose(sc.dq0, dq_d + de, atol=1e-15)
    info = sc.initial_json()
    assert info["q"] == sc.q0.tolist() and info["error_q"] == e.tolist() and info["text"] == sc.initial_text()


def test_tracking_states_its_initial_error():
    text = get_scenario("tracking").initial_text()
    assert text.startswith("initial state (section 4.1): q(0) = [-45, -36, 30, 45, 36] deg")
    assert "initial error q(0) - q_d(0) = [-45, -69.68" in text


def test_simulate_output_states_the_initial_state(capsys):
    data = json.loads(_run(capsys, "--controller", "dic", "--gains", str(GAINS["dic"]), "--scenario", "reaching",
                           "--duration", "0.05", "--json"))
    res = data["results"][0]
    assert res["initial_state"]["text"] == get_scenario("reaching").initial_text()
    assert res["initial_state"]["error_q"] == [0.0] * 5
    text = _run(capsys, "--controller", "dic", "--gains", str(GAINS["dic"]), "--scenario", "shoulder-rotation",
                "--duration", "0.05")
    assert get_scenario("shoulder-rotation").initial_text() in text.splitlines()


# --- 3. figures are named after their scenario ----------------------------------------------------

def test_figure_names_carry_the_scenario():
    assert figure_names("tracking") == ["tracking_q.png", "tracking_errors.png", "tracking_torques.png"]
    assert figure_names("reaching") == ["reaching_q.png", "reaching_errors.png", "reaching_torques.png",
                                        "reaching.png"]


def test_plot_files_of_a_rehabilitation_scenario(capsys, tmp_path):
    _run(capsys, "--controller", "dic", "--gains", str(GAINS["dic"]), "--scenario", "reaching", "--duration", "0.05",
         "--plot", str(tmp_path))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(figure_names("reaching"))
    assert not (tmp_path / "tracking.png").exists()


# --- 4. the paper-conditions cell says which part its margin is of --------------------------------

def test_paper_cell_names_the_evaluable_part():
    from exo_verify.lyapunov.paper_conditions import NOT_EVALUABLE, PaperConditions
    from exo_verify.lyapunov.report import paper_cell

    ne = PaperConditions("not evaluable", 1.02, {}, NOT_EVALUABLE["dic"])
    assert paper_cell(ne) == "not evaluable (evaluable part: min margin 1.02)"
    assert paper_cell(PaperConditions("fail", -0.00563, {}, NOT_EVALUABLE["3sta"])) == \
        "fail (evaluable part: min margin -0.00563)"
    assert paper_cell(PaperConditions("pass", 0.5, {}, [])) == "pass (min margin 0.5)"
    assert paper_cell(PaperConditions("fail", -np.inf, {}, NOT_EVALUABLE["dic"])) == "fail"
    assert paper_cell(None) == "-"
