"""Monte Carlo evidence for a proven robot-level verdict (evidence only; nothing proven rests on it).

:func:`monte_carlo_evidence` runs the closed loop (the simulator, the same controller code) at
10 kHz from initial errors on the boundary of the reported region of attraction, on plants drawn
from the uncertainty block at the verdict's scale, with the integral state set so that e3(0) is
on the boundary of its range too (L(0) = B^-1 (e3(0) + ddq_d - a) on the simulated plant).  Per run
it records

* when the errors enter, and stay in, the sampling-accuracy band (``band`` per joint: ten times the
  steady |e1| of the nominal plant started on the trajectory, measured at the same rate), which the
  proven settling-time bound T must not undercut;
* the largest |delta_rest_j| = |(B' L + a' - dddq_d)_j| measured along the run: within a sample
  interval L is held, so e3 = B L + a - ddq_d moves by exactly the integral of delta_rest, and
  (e3(t_k+1^-) - e3(t_k)) / h is its mean over the interval (computed from the model's own
  functions, independently of the interval bounds);
* the box of errors, e3 and u0 the run actually visited, and the model bounds on that box: the
  measured delta_rest must lie below them (a test of the bounds on real trajectories).  Whether
  the run stayed inside the verdict's invariant box is reported too: the sampled-data loop
  chatters in a band of order h^3 (``exo-verify simulate --accuracy``), and when that band is
  wider than the proven continuous-time region the run leaves it, which the continuous-time
  verdict does not cover.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...controllers import get_law
from .model_bounds import ModelRegion, model_bounds

#: sample period (s) and duration (s) of the runs
EVIDENCE_H, EVIDENCE_DURATION = 1e-4, 2.0


def e3_function(model, scenario, compensation: bool, disturbance: bool) -> ca.Function:
    """``e3(q, dq, L, t, p)`` = B L + a - ddq_d with B = M^-1 M_nom, a = M^-1 (c h_nom - h - F)."""
    from ...simulate.disturbance import disturbance_expr

    n = model.n
    q, dq, L = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("L", n)
    t, p = ca.SX.sym("t"), ca.SX.sym("p", len(model.p_nominal))
    M = model.parametric.M(q, p)
    h = model.parametric.inverse_dynamics(q, dq, ca.DM.zeros(n), p)
    rhs = -h - (disturbance_expr(t, q, dq) if disturbance else 0)
    if compensation:
        rhs = rhs + model.inverse_dynamics(q, dq, ca.DM.zeros(n))
    B = ca.solve(M, model.M(q))
    a = ca.solve(M, rhs)
    e3 = ca.mtimes(B, L) + a - scenario.desired(t)[2]
    return ca.Function("e3", [q, dq, L, t, p], [e3, B, a])


@dataclass
class Evidence:
    """Per run: time to enter the band (s, NaN = never), largest measured |delta_rest_j|; the bounds."""

    enter: np.ndarray
    delta_measured: np.ndarray       # (runs, n)
    delta_bound: np.ndarray          # (n,) the verdict's bounds of |delta_rest| (on its invariant box)
    visited_bound: np.ndarray        # (runs, n) the model bounds on the box each run visited
    stayed: np.ndarray               # (runs,) the run stayed inside the verdict's invariant box
    band: np.ndarray                 # (n,) rad
    settling_time_bound: float
    runs: int

    @property
    def ok(self) -> bool:
        """Every run entered the band within T and every measured delta_rest is below the bound of the
        box it visited (and below the verdict's bound when it stayed in the verdict's box)."""
        inside = self.delta_measured[self.stayed] <= self.delta_bound
        return bool(np.all(self.enter <= self.settling_time_bound) and np.all(self.delta_measured <= self.visited_bound)
                    and np.all(inside))

    def summary(self) -> str:
        worst = self.delta_measured.max(axis=0)
        return (f"{self.runs} runs at {1 / EVIDENCE_H:g} Hz from the boundary of the region of attraction: every run "
                f"in the band ({np.array2string(self.band, precision=3)} rad) after at most "
                f"{np.nanmax(self.enter):.3g} s (T = {self.settling_time_bound:.4g} s); {int(self.stayed.sum())} of "
                f"{self.runs} stayed inside the verdict's invariant box; largest |delta_rest| measured "
                f"{np.array2string(worst, precision=4)}, below the model bounds of the boxes the runs visited in "
                f"{int(np.sum(np.all(self.delta_measured <= self.visited_bound, axis=1)))} of {self.runs} runs "
                f"(verdict's bound {np.array2string(self.delta_bound, precision=4)}): "
                f"{'consistent' if self.ok else 'INCONSISTENT'}")


def _boundary_point(rng, box, j):
    """A point on the boundary of joint j's box: one coordinate at +-max, the others uniform inside."""
    r = np.array([box["e1_max"][j], box["e2_max"][j], box["e3_max"][j]])
    x = rng.uniform(-1, 1, 3) * r
    k = rng.integers(0, 3)
    x[k] = r[k] * (1 if rng.random() < 0.5 else -1)
    return x


def _band(model, gainset, sc, opts, f):
    from ...simulate.loop import simulate

    q, dq, _ = (np.asarray(v).ravel() for v in sc.desired(0.0))
    L0 = initial_integral_state(f, q, dq, model.p_nominal, np.zeros(model.n), sc)
    r = simulate(model, sc, gainset.controller, gainset.gains, model.p_nominal, EVIDENCE_DURATION, opts,
                 np.concatenate([q, dq, L0]))
    tail = r.t >= EVIDENCE_DURATION / 2
    return 10 * np.max(np.abs(r.q - r.q_d)[tail], axis=0) + 1e-15


def initial_integral_state(f, q, dq, p, e3, sc):
    """L(0) that gives e3(0) = ``e3`` on the plant p (e3 = B L + a - ddq_d, from :func:`e3_function`,
    so the loop's compensation and disturbance flags are those ``f`` was built with)."""
    _, B, a = (np.asarray(v) for v in f(q, dq, np.zeros(len(q)), 0.0, p))
    ddq_d = np.asarray(sc.desired(0.0)[2]).ravel()
    return np.linalg.solve(B, e3 + ddq_d - a.ravel())


def monte_carlo_evidence(model, gainset, rep, scenario, runs: int = 200, seed: int = 0) -> Evidence:
    """Runs of the module docstring for the proven report ``rep`` (tau = M_nom u unless rep says otherwise)."""
    from ...simulate.loop import LoopOptions, simulate

    opts = LoopOptions(h=EVIDENCE_H, compensation=rep.compensation, disturbance=rep.disturbance)
    f = e3_function(model, scenario, rep.compensation, rep.disturbance)
    band = _band(model, gainset, scenario, opts, f)
    bound = np.array([j.delta_rest for j in rep.joints])
    rng = np.random.default_rng(seed)
    n = model.n
    enter, measured, visited = np.full(runs, np.nan), np.zeros((runs, n)), np.zeros((runs, n))
    stayed = np.zeros(runs, bool)
    law = get_law(gainset.controller)
    s1, s2 = ca.SX.sym("e1", n), ca.SX.sym("e2", n)
    u0_fun = ca.Function("u0", [s1, s2], [law.feedback(s1, s2, {g: ca.DM(np.asarray(v, float))
                                                                   for g, v in gainset.gains.items()})])
    inv = {k: np.asarray(rep.region[k]) for k in ("e1_max", "e2_max", "e3_max")}
    q_d0, dq_d0, _ = (np.asarray(v).ravel() for v in scenario.desired(0.0))
    for k in range(runs):
        p = model.perturbed_parameters(rng.uniform(-1, 1, 3 * n) * rep.uncertainty_scale)
        x = np.array([_boundary_point(rng, rep.initial_box, j) for j in range(n)])
        q0, dq0 = q_d0 + x[:, 0], dq_d0 + x[:, 1]
        L0 = initial_integral_state(f, q0, dq0, p, x[:, 2], scenario)
        r = simulate(model, scenario, gainset.controller, gainset.gains, p, EVIDENCE_DURATION, opts,
                     np.concatenate([q0, dq0, L0]))
        inside = np.all(np.abs(r.q - r.q_d) <= band, axis=1)
        outside = np.nonzero(~inside)[0]
        enter[k] = 0.0 if outside.size == 0 else (r.t[outside[-1] + 1] if outside[-1] + 1 < len(r.t) else np.nan)
        N = len(r.t) - 1
        F = f.map(N)
        plus = np.asarray(F(r.q[:-1].T, r.dq[:-1].T, r.L[:-1].T, r.t[None, :-1], np.tile(p[:, None], (1, N)))[0])
        minus = np.asarray(F(r.q[1:].T, r.dq[1:].T, r.L[:-1].T, r.t[None, 1:], np.tile(p[:, None], (1, N)))[0])
        measured[k] = np.max(np.abs(minus - plus) / EVIDENCE_H, axis=1)
        e = (r.q - r.q_d, r.dq - r.dq_d, plus.T)
        u0 = np.asarray(u0_fun.map(N)(e[0][:-1].T, e[1][:-1].T)).T
        box = [np.max(np.abs(v), axis=0) for v in e] + [np.max(np.abs(u0), axis=0)]
        stayed[k] = all(np.all(box[i] <= inv[key]) for i, key in enumerate(("e1_max", "e2_max", "e3_max")))
        mb = model_bounds(model, scenario, ModelRegion(*box), uncertainty_scale=rep.uncertainty_scale,
                          compensation=rep.compensation, disturbance=rep.disturbance)
        visited[k] = mb.delta_rest
    return Evidence(enter, measured, bound, visited, stayed, band, float(rep.settling_time_bound), runs)
