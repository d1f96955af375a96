"""Speed of the closed-loop simulation.  Run:  python benchmarks/bench_simulate.py [--mc N]

Measures, in one run:
1. build of the compiled 10 s tracking rollout (derive + generate C + gcc), cold (empty cache)
   and warm (library found in the disk cache by content hash);
2. one 10 s tracking rollout at 1 kHz (3-STA, Table 1 gains, a sampled plant, eq. 31 on):
   median wall time of the compiled Function;
3. the same rollout written the way a Python user would: a Python loop over the 10,000
   samples calling the model's CasADi Functions (controller, M_nom, 4 x forward dynamics of
   RK4) per step with NumPy in between -- same numerics, so the results must agree; and
   scipy's solve_ivp (RK45, rtol 1e-8) per sample, timed on the first 1 s and scaled x10;
4. Monte Carlo: 1,000 sampled plants (Function.map, 2 threads), progress bar, RMSE and
   max-torque distributions per joint.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from exo_verify.controllers import get_law  # noqa: E402
from exo_verify.gains import load_gains  # noqa: E402
from exo_verify.simulate import loop  # noqa: E402
from exo_verify.simulate.experiments import monte_carlo  # noqa: E402
from exo_verify.simulate.loop import LoopOptions, compiled_rollout, rollout_args  # noqa: E402
from exo_verify.simulate.scenarios import get_scenario  # noqa: E402
from exo_verify.symbolic_model import build_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
H, N = 1e-3, 10000


def python_loop(model, sc, gains, p, n_steps):
    """Sampled-data loop in Python: per step 1 controller + 1 M + 4 forward-dynamics Function calls."""
    n = model.n
    law = get_law("3sta")
    e1, e2, L = ca.SX.sym("e1", n), ca.SX.sym("e2", n), ca.SX.sym("L", n)
    k = {name: ca.DM(gains[name]) for name in law.gain_names}
    u, dL = law.control(e1, e2, L, k)
    ctrl = ca.Function("ctrl", [e1, e2, L], [u, dL])
    fd, M = model.parametric.forward_dynamics, model.M
    ph = np.arange(n) * np.pi / 5
    amp_t = [(0.2, 3, np.sin), (0.1, 4, np.cos), (0.1, 3, np.sin), (0.1, 4, np.cos), (0.15, 4, np.sin)]

    def f_ext(t, q, dq):
        return 0.15 * dq + 0.1 * q + np.array([a * fn(w * t) for a, w, fn in amp_t])

    def acc(t, q, dq, tau):
        return np.asarray(fd(q, dq, tau - f_ext(t, q, dq), p)).ravel()

    q, dq, Lv = sc.q0.copy(), sc.dq0.copy(), np.zeros(n)
    Q = np.empty((n_steps + 1, n))
    Q[0] = q
    for kk in range(n_steps):
        t = kk * H
        uk, dLk = (np.asarray(v).ravel() for v in ctrl(q - np.sin(t + ph), dq - np.cos(t + ph), Lv))
        tau = np.asarray(M(q) @ ca.DM(uk)).ravel()
        k1q, k1v = dq, acc(t, q, dq, tau)
        k2q, k2v = dq + H / 2 * k1v, acc(t + H / 2, q + H / 2 * k1q, dq + H / 2 * k1v, tau)
        k3q, k3v = dq + H / 2 * k2v, acc(t + H / 2, q + H / 2 * k2q, dq + H / 2 * k2v, tau)
        k4q, k4v = dq + H * k3v, acc(t + H, q + H * k3q, dq + H * k3v, tau)
        q = q + H / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        dq = dq + H / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        Lv = Lv + H * dLk
        Q[kk + 1] = q
    return Q


def scipy_loop(model, sc, gains, p, n_steps):
    """Sampled-data loop with scipy.integrate.solve_ivp (RK45) over every sample interval."""
    from scipy.integrate import solve_ivp

    n = model.n
    law = get_law("3sta")
    e1, e2, L = ca.SX.sym("e1", n), ca.SX.sym("e2", n), ca.SX.sym("L", n)
    u, dL = law.control(e1, e2, L, {name: ca.DM(gains[name]) for name in law.gain_names})
    ctrl = ca.Function("ctrl", [e1, e2, L], [u, dL])
    fd = model.parametric.forward_dynamics
    ph = np.arange(n) * np.pi / 5
    amp = np.array([0.2, 0.1, 0.1, 0.1, 0.15])
    x, Lv = np.concatenate([sc.q0, sc.dq0]), np.zeros(n)
    for kk in range(n_steps):
        t = kk * H
        uk, dLk = (np.asarray(v).ravel() for v in ctrl(x[:n] - np.sin(t + ph), x[n:] - np.cos(t + ph), Lv))
        tau = np.asarray(model.M(x[:n]) @ ca.DM(uk)).ravel()

        def rhs(s, y):
            w = np.array([np.sin(3 * s), np.cos(4 * s), np.sin(3 * s), np.cos(4 * s), np.sin(4 * s)])
            fe = 0.15 * y[n:] + 0.1 * y[:n] + amp * w
            return np.concatenate([y[n:], np.asarray(fd(y[:n], y[n:], tau - fe, p)).ravel()])

        x = solve_ivp(rhs, (t, t + H), x, rtol=1e-8, atol=1e-10).y[:, -1]
        Lv = Lv + H * dLk
    return x


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mc", type=int, default=1000, help="Monte Carlo plants (default 1000)")
    a = ap.parse_args()
    os.environ["EXO_VERIFY_CACHE"] = tempfile.mkdtemp(prefix="exo-bench-")
    model = build_model()
    sc = get_scenario("tracking")
    gs = load_gains(ROOT / "examples" / "gains" / "table1_3sta.yaml")
    p = model.sample_parameters(np.random.default_rng(0), 1)[0]
    opts = LoopOptions()
    print(f"CPU cores: {os.cpu_count()}, load average: {os.getloadavg()[0]:.2f}")

    t0 = time.perf_counter()
    f, _ = compiled_rollout(model, sc, "3sta", N, opts)
    cold = time.perf_counter() - t0
    loop.forget_compiled()
    t0 = time.perf_counter()
    f, _ = compiled_rollout(model, sc, "3sta", N, opts)
    warm = time.perf_counter() - t0
    print(f"build of the 10 s rollout: cold {cold:.2f} s (derive + C + gcc), warm {warm:.2f} s (disk cache)")

    args = rollout_args(model, sc, "3sta", gs.gains, N, opts)
    x0 = np.concatenate([sc.q0, sc.dq0, np.zeros(model.n)])
    tg = (np.arange(N) * H).reshape(1, -1)
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        xs, _ = f(x0, tg, p, args["gains"], args["cfg"], args["noise"])
        times.append(time.perf_counter() - t0)
    roll = statistics.median(times)
    c0 = time.process_time()
    f(x0, tg, p, args["gains"], args["cfg"], args["noise"])
    cpu1 = time.process_time() - c0
    print(f"compiled rollout, 10 s at 1 kHz (10,000 samples, RK4): median {roll * 1e3:.1f} ms "
          f"(min {min(times) * 1e3:.1f} ms) over {len(times)} runs; {cpu1 * 1e3:.1f} ms CPU time")

    t0 = time.perf_counter()
    Q = python_loop(model, sc, gs.gains, p, N)
    py = time.perf_counter() - t0
    diff = np.max(np.abs(Q[1:] - np.asarray(xs)[:model.n].T))
    print(f"Python loop over samples calling the model's Functions: {py:.2f} s -> ratio {py / roll:.0f}x "
          f"(max |q difference| vs compiled: {diff:.1e} rad)")

    n_sp = 1000
    t0 = time.perf_counter()
    scipy_loop(model, sc, gs.gains, p, n_sp)
    sp = (time.perf_counter() - t0) * N / n_sp
    print(f"scipy solve_ivp per sample: {sp:.1f} s for 10 s (timed on the first 1 s, x10) -> ratio {sp / roll:.0f}x")

    c0 = time.process_time()
    mc = monte_carlo(gs, a.mc, "tracking", model, 10.0, opts, seed=1)
    cpu = time.process_time() - c0
    print(mc.format_table())
    print(f"Monte Carlo: {mc.seconds:.1f} s wall, {cpu:.1f} s CPU ({cpu / a.mc * 1e3:.1f} ms CPU per rollout); "
          f"load average now {os.getloadavg()[0]:.2f} (other jobs share the cores)")


if __name__ == "__main__":
    main()
