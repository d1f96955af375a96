"""The generated C controller step: strict compilation, and the same torques as the simulator's step.

The Python reference is the simulator's own controller step
(:func:`exo_verify.simulate.controller_step.controller_step_function`, gains as inputs, evaluated by
CasADi in Python); the C is ``exo_controller.c`` written by ``exo-verify codegen --gains``, compiled
with ``gcc -std=c99 -Wall -Wextra -Werror -O2`` and called through ctypes.
"""

import subprocess

import casadi as ca
import numpy as np
import pytest
from conftest import EXAMPLES

from exo_verify.cli.main import main
from exo_verify.gains import load_gains
from exo_verify.simulate.controller_c import ControllerCOptions, ControllerLibrary, compile_controller, write_firmware_c
from exo_verify.simulate.controller_step import controller_step_function
from exo_verify.simulate.loop import LoopOptions, gain_vector, simulate
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model.codegen import STRICT_FLAGS

GAINS = EXAMPLES / "gains"
#: the shipped robot's gains files (ur5_dic.yaml and panda_dic.yaml belong to the robots of examples/robots)
SHIPPED = sorted(p.name for p in GAINS.glob("*.yaml") if (load_gains(p).robot or {}).get("file") is None)
H = 1e-3


def _compensation(name: str) -> bool:
    return "compensated" in name  # the robot-level set proven with the nominal compensation


@pytest.fixture(scope="module")
def firmware(default_model, tmp_path_factory):
    """gains file name -> (ControllerLibrary, gain set, compensation, output dir): every shipped file,
    generated and compiled with the strict flags once per module."""
    out = {}
    for name in SHIPPED:
        gs = load_gains(GAINS / name)
        comp = _compensation(name)
        d = tmp_path_factory.mktemp(name.replace(".", "_"))
        write_firmware_c(default_model, gs, d, ControllerCOptions(h=H, compensation=comp))
        lib = compile_controller(d / "exo_controller.c", d / "libexo_controller.so", STRICT_FLAGS)
        out[name] = (ControllerLibrary(lib, "exo_controller", default_model.n), gs, comp, d)
    return out


def _python_step(model, gs, comp):
    """The simulator's step with this gain set: (q, dq, q_d, dq_d, ddq_d, L) -> (tau, L_next).

    The step Function is called inside an MX wrapper taking the six inputs stacked, so a call from
    Python converts one array (CasADi's conversion of NumPy inputs costs more than the step)."""
    n = model.n
    step = controller_step_function(model, gs.controller, H, comp)
    g, lim = gain_vector(gs.controller, gs.gains, n), np.full(n, np.inf)
    z = ca.MX.sym("z", 6 * n)
    tau, L_next = step(*[z[i * n:(i + 1) * n] for i in range(6)], g, float(comp), lim)
    ref = ca.Function("ref", [z], [ca.vertcat(tau, L_next)])

    def call(*x):
        out = np.asarray(ref(np.concatenate(x))).ravel()
        return out[:n], out[n:]
    return call


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _plant_step(model, p):
    """One RK4 step of h of the true plant (parameters p), torque held: [x; tau] -> x_next, x = [q; dq]."""
    n = model.n
    x, tau = ca.SX.sym("x", 2 * n), ca.SX.sym("tau", n)

    def f(y):
        return ca.vertcat(y[n:], model.parametric.forward_dynamics(y[:n], y[n:], tau, p))
    k1 = f(x)
    k2 = f(x + H / 2 * k1)
    k3 = f(x + H / 2 * k2)
    k4 = f(x + H * k3)
    return ca.Function("plant", [ca.vertcat(x, tau)], [x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])


@pytest.mark.parametrize("name", ["table1_dic.yaml", "table1_3sta.yaml", "table2_ntsmc.yaml"])
def test_c_step_in_closed_loop_matches_the_python_law(firmware, default_model, name):
    """(a) 10 s at 1 kHz (10,000 steps), tracking eq. 30 on a plant drawn from the uncertainty set:
    the C step is the controller (its torque and L_next are fed back), the Python law is evaluated
    at the same states; torques and integral states agree to 1e-12 relative at every step."""
    lib, gs, comp, _ = firmware[name]
    model, n = default_model, default_model.n
    py = _python_step(model, gs, comp)
    plant = _plant_step(model, model.sample_parameters(np.random.default_rng(7), 1)[0])
    scen = get_scenario("tracking", n)
    N = 10_000
    q_d, dq_d, ddq_d = scen.evaluate(np.arange(N) * H)
    x, L = np.concatenate([scen.q0, scen.dq0]), np.zeros(n)
    worst_tau = worst_L = 0.0
    for k in range(N):
        tau_c, L_c = lib(x[:n], x[n:], q_d[k], dq_d[k], ddq_d[k], L)
        tau_p, L_p = py(x[:n], x[n:], q_d[k], dq_d[k], ddq_d[k], L)
        worst_tau = max(worst_tau, _rel(tau_c, tau_p))
        if gs.controller != "ntsmc":
            worst_L = max(worst_L, _rel(L_c, L_p))
        x, L = np.asarray(plant(np.concatenate([x, tau_c]))).ravel(), L_c
    assert worst_tau <= 1e-12 and worst_L <= 1e-12, (worst_tau, worst_L)
    assert np.all(np.isfinite(x)) and np.abs(x[:n] - q_d[-1]).max() < 2.0  # a real closed loop, not a blow-up


def test_c_step_reproduces_the_simulators_rollout(firmware, default_model):
    """The simulator's rollout (sampled plant, disturbance of eq. 31, 10 s): fed its states, the C step
    gives the torque the simulator applied and the integral state it carried, to 1e-12 relative."""
    lib, gs, comp, _ = firmware["table1_dic.yaml"]
    model = default_model
    p = model.sample_parameters(np.random.default_rng(3), 1)[0]
    r = simulate(model, get_scenario("tracking", model.n), gs.controller, gs.gains, p, 10.0,
                 LoopOptions(h=H, compensation=comp))
    _, _, ddq_d = get_scenario("tracking", model.n).evaluate(r.t)
    assert len(r.tau) == 10_000
    for k in range(len(r.tau)):
        tau_c, L_c = lib(r.q[k], r.dq[k], r.q_d[k], r.dq_d[k], ddq_d[k], r.L[k])
        assert _rel(tau_c, r.tau[k]) <= 1e-12, k
        assert _rel(L_c, r.L[k + 1]) <= 1e-12, k


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_gains_file_compiles_strictly_and_matches(firmware, default_model, name):
    """(b) every file of examples/gains/: compiled with -std=c99 -Wall -Wextra -Werror -O2 (the fixture),
    equal to the Python step at 500 random states."""
    lib, gs, comp, d = firmware[name]
    py = _python_step(default_model, gs, comp)
    rng = np.random.default_rng(11)
    for _ in range(500):
        x = [rng.uniform(-2, 2, default_model.n) for _ in range(6)]
        tau_c, L_c = lib(*x)
        tau_p, L_p = py(*x)
        assert _rel(tau_c, tau_p) <= 1e-12
        assert np.abs(L_c - L_p).max() <= 1e-12 * max(1.0, np.abs(L_p).max())
    ext = ca.external("exo_controller_step", str(d / "libexo_controller.so"))  # the CasADi entry point
    tau_e, L_e = (np.asarray(v).ravel() for v in ext(*x))
    assert _rel(tau_e, tau_p) <= 1e-12 and np.abs(L_e - L_p).max() <= 1e-12 * max(1.0, np.abs(L_p).max())
    header = (d / "exo_controller.h").read_text()
    assert "int exo_controller(const casadi_real* q" in header and "EXO_CONTROLLER_SAMPLE_PERIOD 0.001" in header
    for k, v in gs.gains.items():
        assert f"{k} = [{', '.join(repr(float(x)) for x in v)}]" in header


def test_the_example_loop_compiles_strictly_and_tracks_like_the_simulator(firmware, default_model):
    """controller_main.c + exo_controller.c + exo_model.c with the strict flags; its 1 kHz loop against the
    nominal plant prints the torques the simulator applies (nominal plant, no disturbance)."""
    _, gs, comp, d = firmware["table1_dic.yaml"]
    exe = d / "controller_example"
    subprocess.run(["gcc", *STRICT_FLAGS, str(d / "controller_main.c"), str(d / "exo_controller.c"),
                    str(d / "exo_model.c"), "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe), "1000"], check=True, capture_output=True, text=True).stdout.splitlines()
    rows = np.array([[float(v) for v in line.split()[3:]] for line in out if line.startswith("t ")])
    assert rows.shape == (10, default_model.n) and out[-1].startswith("final |q - q_d|")
    r = simulate(default_model, get_scenario("tracking", default_model.n), gs.controller, gs.gains, None, 1.0,
                 LoopOptions(h=H, disturbance=False))
    for row, ref in zip(rows, r.tau[::100]):
        assert _rel(row, ref) <= 1e-9  # printed to 17 digits; the plants are two RK4 codes


def test_codegen_command_writes_the_controller(tmp_path, capsys):
    out = tmp_path / "gen"
    assert main(["codegen", "--out", str(out), "--controller", "3sta", "--gains", str(GAINS / "table1_3sta.yaml"),
                 "--controller-name", "arm_ctrl", "--torque-limit", "40", "--compensation"]) == 0
    text = capsys.readouterr().out
    assert "controller_main.c" in text and "arm_ctrl.c" in text
    names = sorted(p.name for p in out.iterdir())
    assert names == ["arm_ctrl.c", "arm_ctrl.h", "controller_main.c", "exo_model.c", "exo_model.h", "main.c"]
    header = (out / "arm_ctrl.h").read_text()
    assert "|tau_j| <= 40.0 N m" in header and "C_nom(q, dq) dq + G_nom(q)" in header
    assert "int arm_ctrl(const casadi_real* q" in header


def _three_joint_gains(tmp_path):
    p = tmp_path / "three.yaml"
    p.write_text("controller: dic\ngains:\n  k1: [1, 2, 3]\n  k2: [1, 2, 3]\n  k3: [1, 2, 3]\n")
    return p


@pytest.mark.parametrize("case", ["joints", "unknown-controller", "disagree", "not-writable", "under-a-file",
                                  "no-gains", "option-without-gains", "name-clash", "bad-period"])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, case):
    """(c) one line on stderr naming the problem, exit status 2, no file written."""
    out = tmp_path / "gen"
    dic = str(GAINS / "table1_dic.yaml")
    args = {
        "joints": ["--gains", str(_three_joint_gains(tmp_path))],
        "unknown-controller": ["--controller", "pid", "--gains", dic],
        "disagree": ["--controller", "3sta", "--gains", dic],
        "not-writable": ["--gains", dic],
        "under-a-file": ["--gains", dic],
        "no-gains": ["--controller", "dic"],
        "option-without-gains": ["--torque-limit", "10"],
        "name-clash": ["--gains", dic, "--controller-name", "exo_model"],
        "bad-period": ["--gains", dic, "--sample-period", "0"],
    }[case]
    expect = {"joints": "3 joints in the gains file", "unknown-controller": "invalid choice: 'pid'",
              "disagree": "--controller 3sta", "not-writable": "cannot create or write",
              "under-a-file": "cannot create or write", "no-gains": "needs --gains",
              "option-without-gains": "--torque-limit", "name-clash": "--controller-name",
              "bad-period": "--sample-period"}[case]
    if case == "not-writable":
        out = "/proc/exo-verify-codegen-test"  # not writable even for root
    if case == "under-a-file":
        (tmp_path / "afile").write_text("x")
        out = tmp_path / "afile" / "gen"
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["codegen", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and expect in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_a_failed_move_leaves_nothing(default_model, tmp_path, monkeypatch):
    """Files are generated first and moved in together; a failure in the middle takes back what moved."""
    import shutil

    real, calls = shutil.move, []

    def failing(src, dst):
        calls.append(dst)
        if len(calls) == 4:
            raise OSError(28, "No space left on device")
        return real(src, dst)
    monkeypatch.setattr(shutil, "move", failing)
    with pytest.raises(OSError):
        write_firmware_c(default_model, load_gains(GAINS / "table1_dic.yaml"), tmp_path / "gen")
    assert not (tmp_path / "gen").exists() and len(calls) == 4


def test_a_comment_closer_in_the_robot_name_does_not_break_the_c(tmp_path, capsys):
    """The robot name and the gains path go into a C comment: a ``*/`` in them must not end it."""
    from exo_verify.symbolic_model.robot import default_robot_path

    robot = tmp_path / "r.yaml"
    text = default_robot_path().read_text()
    robot.write_text("\n".join('name: "evil */ robot"' if line.startswith("name:") else line
                               for line in text.splitlines()) + "\n")
    out = tmp_path / "gen"
    assert main(["codegen", "--out", str(out), "--robot", str(robot), "--gains", str(GAINS / "table1_dic.yaml")]) == 0
    capsys.readouterr()
    subprocess.run(["gcc", *STRICT_FLAGS, "-c", str(out / "exo_controller.c"), "-o", str(tmp_path / "c.o")],
                   check=True, capture_output=True)
