"""Speed of the closed-loop simulation.  Run:  python benchmarks/bench_simulate.py [--quick] [--mc N]

Measures, in one run (figures also written to ``benchmarks/results/simulate.json``):
1. build of the compiled 10 s tracking rollout (derive + generate C + gcc), cold (empty cache)
   and warm (library found in the disk cache by content hash);
2. the floor of one rollout: the parametric forward dynamics with true parameters p
   (``model.parametric.forward_dynamics``, the function RK4 integrates) and the controller step
   (:func:`exo_verify.simulate.controller_step.controller_step_function`), generated to C and timed
   in a tight C loop (ns per call); floor = 4 x 10,000 x FD + 10,000 x controller;
3. one 10 s tracking rollout at 1 kHz (3-STA, Table 1 gains, a sampled plant, eq. 31 on): CPU time
   of the compiled rollout called from Python with NumPy arrays, and its ratio to the floor
   (target <= 1.25).  The C loops and the rollout are measured alternately, ``repeats`` times,
   and the minimum of each is kept (the cores are shared with other jobs);
4. the same rollout written the way a Python user would: a Python loop over the samples
   calling the model's CasADi Functions (controller, M_nom, 4 x forward dynamics of RK4) per
   step with NumPy in between -- same numerics, so the results must agree; and scipy's
   solve_ivp (RK45, rtol 1e-8) per sample, timed on the first 1 s (--quick: 0.2 s) and scaled;
5. Monte Carlo: 1,000 sampled plants (--quick: 200; a pool of 2 threads, one compiled metrics
   rollout per plant): wall time, CPU time, the ratio of the wall time to 1,000 x one rollout's
   CPU time / 2 (target <= 1.3), the CPU per plant over one rollout's CPU, and the thread
   efficiency CPU / (2 x wall) (below 1 when other jobs hold the cores; as a control, the cores
   two plain C threads get just before and after, and the ratio at that availability); and its
   fixed costs: build, drawing the plants.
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
sys.path.insert(0, str(Path(__file__).resolve().parent))

from c_timing import build_timer, cores_available  # noqa: E402
from figures import write_figures  # noqa: E402

from exo_verify.compile_cache import call_numpy  # noqa: E402
from exo_verify.controllers import get_law  # noqa: E402
from exo_verify.gains import load_gains  # noqa: E402
from exo_verify.simulate import loop  # noqa: E402
from exo_verify.simulate.controller_step import controller_step_function  # noqa: E402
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

        def rhs(s, y, tau=tau):   # this sample interval's torque, fixed at definition
            w = np.array([np.sin(3 * s), np.cos(4 * s), np.sin(3 * s), np.cos(4 * s), np.sin(4 * s)])
            fe = 0.15 * y[n:] + 0.1 * y[:n] + amp * w
            return np.concatenate([y[n:], np.asarray(fd(y[:n], y[n:], tau - fe, p)).ravel()])

        x = solve_ivp(rhs, (t, t + H), x, rtol=1e-8, atol=1e-10).y[:, -1]
        Lv = Lv + H * dLk
    return x


def c_timer(model, sc, gains, p, opts):
    """C-loop timer of the parametric forward dynamics (true p) and the controller step (Table 1 gains)."""
    n = model.n
    ctrl = controller_step_function(model, "3sta", opts.h, opts.compensation)
    g = loop.gain_vector("3sta", gains, n)
    q_d, dq_d, ddq_d = (np.asarray(v).ravel() for v in sc.desired(0.5))
    fd_in = [sc.q0, sc.dq0, np.full(n, 0.3), p]
    ctrl_in = [sc.q0, sc.dq0, q_d, dq_d, ddq_d, np.zeros(n), g, [float(opts.compensation)], np.full(n, np.inf)]
    return build_timer([("forward_dynamics", model.parametric.forward_dynamics, fd_in),
                        ("controller_step", ctrl, ctrl_in)], reps=50_000, rounds=3)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="Monte Carlo of 200, fewer repeats, short baselines (< 40 s)")
    ap.add_argument("--mc", type=int, default=None, help="Monte Carlo plants (default 1000; --quick 200)")
    a = ap.parse_args()
    n_mc = a.mc or (200 if a.quick else 1000)
    repeats = 3 if a.quick else 7
    os.environ["EXO_VERIFY_CACHE"] = tempfile.mkdtemp(prefix="exo-bench-")
    model = build_model()
    sc = get_scenario("tracking")
    gs = load_gains(ROOT / "examples" / "gains" / "table1_3sta.yaml")
    p = model.sample_parameters(np.random.default_rng(0), 1)[0]
    opts = LoopOptions()
    load0 = os.getloadavg()[0]
    print(f"CPU cores: {os.cpu_count()}, load average: {load0:.2f}")
    fig = {"quick": a.quick, "load_average_start": load0}

    t0 = time.perf_counter()
    f, _ = compiled_rollout(model, sc, "3sta", N, opts)
    cold = time.perf_counter() - t0
    loop.forget_compiled()
    t0 = time.perf_counter()
    f, _ = compiled_rollout(model, sc, "3sta", N, opts)
    warm = time.perf_counter() - t0
    print(f"build of the 10 s rollout: cold {cold:.2f} s (derive + C + gcc), warm {warm:.2f} s (disk cache)")
    fig.update(build_cold_s=cold, build_warm_s=warm)

    args = rollout_args(model, sc, "3sta", gs.gains, N, opts)
    x0 = np.concatenate([sc.q0, sc.dq0, np.zeros(model.n)])
    tg = (np.arange(N) * H).reshape(1, -1)
    inputs = (x0, tg, p, args["gains"], args["cfg"], args["noise"])
    timer = c_timer(model, sc, gs.gains, p, opts)
    fd_ns, ctrl_ns, cpu, wall = [], [], [], []
    for _ in range(repeats):             # alternate the C loops and the rollout; keep the minima
        r = timer.run()
        fd_ns.append(r["forward_dynamics"])
        ctrl_ns.append(r["controller_step"])
        for _ in range(2):
            c0, w0 = time.process_time(), time.perf_counter()
            xs, _ = call_numpy(f, *inputs)
            cpu.append(time.process_time() - c0)
            wall.append(time.perf_counter() - w0)
    fd, ctrl, roll = min(fd_ns), min(ctrl_ns), min(cpu)
    floor = (4 * N * fd + N * ctrl) * 1e-9
    print(f"parametric forward dynamics (true p) in a C loop: {fd:.0f} ns/call "
          f"(median {statistics.median(fd_ns):.0f}); "
          f"controller step: {ctrl:.0f} ns/call (median {statistics.median(ctrl_ns):.0f})")
    print(f"floor 4 x {N} x FD + {N} x controller = {floor * 1e3:.1f} ms")
    print(f"compiled rollout, 10 s at 1 kHz (10,000 samples, RK4): {roll * 1e3:.1f} ms CPU (min of {len(cpu)}; "
          f"median {statistics.median(cpu) * 1e3:.1f} ms; wall min {min(wall) * 1e3:.1f} ms) "
          f"-> ratio to the floor {roll / floor:.3f} (target <= 1.25)")
    fig.update(fd_ns=fd, controller_ns=ctrl, floor_ms=floor * 1e3, rollout_cpu_ms=roll * 1e3,
               rollout_cpu_median_ms=statistics.median(cpu) * 1e3, rollout_wall_ms=min(wall) * 1e3,
               rollout_over_floor=roll / floor)
    t0 = time.process_time()
    f(*inputs)
    dm = time.process_time() - t0
    print(f"(the same rollout through CasADi's DM call, inputs converted: {dm * 1e3:.1f} ms CPU)")
    fig["rollout_dm_call_cpu_ms"] = dm * 1e3

    n_py = 2000 if a.quick else N
    t0 = time.perf_counter()
    Q = python_loop(model, sc, gs.gains, p, n_py)
    py = (time.perf_counter() - t0) * N / n_py
    diff = np.max(np.abs(Q[1:] - np.asarray(xs)[:model.n, :n_py].T))
    scaled = "" if n_py == N else f" (timed on {n_py} samples, scaled)"
    print(f"Python loop over samples calling the model's Functions: {py:.2f} s{scaled} -> ratio {py / roll:.0f}x "
          f"(max |q difference| vs compiled: {diff:.1e} rad)")
    fig.update(python_loop_s=py, python_loop_ratio=py / roll, python_loop_max_diff=diff)

    n_sp = 200 if a.quick else 1000
    t0 = time.perf_counter()
    scipy_loop(model, sc, gs.gains, p, n_sp)
    sp = (time.perf_counter() - t0) * N / n_sp
    print(f"scipy solve_ivp per sample: {sp:.1f} s for 10 s (timed on the first {n_sp * H:g} s, scaled) "
          f"-> ratio {sp / roll:.0f}x")
    fig.update(scipy_s=sp, scipy_ratio=sp / roll)

    t0 = time.perf_counter()
    model.sample_parameters(np.random.default_rng(1), n_mc)
    sampling = time.perf_counter() - t0
    cores0 = cores_available(2)
    c0 = time.process_time()
    mc = monte_carlo(gs, n_mc, "tracking", model, 10.0, opts, seed=1, progress=False)
    mc_cpu = time.process_time() - c0
    cores = (cores0 + cores_available(2)) / 2
    ideal = n_mc * roll / 2
    print(mc.format_table())
    print(f"Monte Carlo of {n_mc}: {mc.seconds:.2f} s wall (+ build {mc.build_seconds:.2f} s, drawing the plants "
          f"{sampling * 1e3:.1f} ms), {mc_cpu:.1f} s CPU ({mc_cpu / n_mc * 1e3:.1f} ms CPU per rollout); "
          f"ratio to {n_mc} x rollout CPU / 2 = {ideal:.2f} s: {mc.seconds / ideal:.3f} (target <= 1.3); "
          f"CPU per plant / rollout CPU {mc_cpu / n_mc / roll:.3f}; "
          f"thread efficiency CPU / (2 x wall) {mc_cpu / (2 * mc.seconds):.2f}")
    print(f"  control: 2 plain C threads spinning got {cores:.2f} cores (before/after the run, mean); "
          f"at that availability the ideal is {n_mc * roll / cores:.2f} s: "
          f"ratio {mc.seconds * cores / (n_mc * roll):.3f}")
    if n_mc != 1000:
        print(f"  (1,000 plants would take about {mc.seconds * 1000 / n_mc:.1f} s wall)")
    load1 = os.getloadavg()[0]
    print(f"load average now {load1:.2f} (other jobs share the cores)")
    fig.update(mc_plants=n_mc, mc_wall_s=mc.seconds, mc_build_s=mc.build_seconds, mc_sampling_s=sampling,
               mc_cpu_s=mc_cpu, mc_cpu_per_rollout_ms=mc_cpu / n_mc * 1e3, mc_over_ideal=mc.seconds / ideal,
               mc_cpu_per_plant_over_rollout=mc_cpu / n_mc / roll, cores_available=cores,
               mc_over_ideal_at_available_cores=mc.seconds * cores / (n_mc * roll),
               mc_thread_efficiency=mc_cpu / (2 * mc.seconds), mc_wall_per_1000_s=mc.seconds * 1000 / n_mc,
               load_average_end=load1)
    print(f"figures written to {write_figures('simulate', fig)}")


if __name__ == "__main__":
    main()
