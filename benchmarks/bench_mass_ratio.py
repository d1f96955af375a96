"""The bounds of B = M^-1 M_nom with and without the subdivision of the parameter box.

For the shipped robot on the tracking scenario at the zero region, per budget of parameter
sub-boxes (0: the plain enclosure of model_plan), prints the rigorous b-, b+, the largest |B_ji|
per row, the small-gain spectral radius rho(|B_ji| / b-_j) and the delta_rest bound, each against
its sampled extreme and as a ratio, and the seconds of the model-bounds call (the time plan is made
once, before the first timing).

Sampled extremes (lower estimates of the true extremes, never bounds): B at every vertex of the
factor box (2^(3n) parameter sets) at ``--grid`` times of the period, with e = 0; delta_rest from
ModelBounds.sampled_delta_rest.  The vertex extremes of B bound the random samples of
ModelBounds from above on this robot (B is close to affine in the factors).

    python benchmarks/bench_mass_ratio.py [--scale 1] [--budgets 0 16 32] [--grid 24]
"""

from __future__ import annotations

import argparse
import itertools
import time

import casadi as ca
import numpy as np

from exo_verify.lyapunov.robot import mass_ratio
from exo_verify.lyapunov.robot.model_bounds import ModelRegion, model_bounds
from exo_verify.lyapunov.robot.model_leaves import parameter_expr
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import build_model


def vertex_extremes(model, scenario, scale: float, grid: int) -> tuple:
    """(min B_jj, max B_jj, max |B_ji| (n, n)) over the vertices of |u| <= scale at ``grid`` times."""
    n, k = model.n, 3 * model.n
    q, u = ca.SX.sym("q", n), ca.SX.sym("u", k)
    mass = ca.Function("M", [q, u], [model.parametric.M(q, parameter_expr(model.robot, u))])
    t = ca.SX.sym("t")
    desired = ca.Function("q_d", [t], [scenario.desired(t)[0]])
    vertices = scale * np.array(list(itertools.product((-1.0, 1.0), repeat=k))).T
    batch = mass.map(vertices.shape[1])
    lo, hi, coupling = np.full(n, np.inf), np.zeros(n), np.zeros((n, n))
    for time_point in np.linspace(0.0, scenario.period, grid, endpoint=False):
        qd = np.asarray(desired(time_point)).ravel()
        m_nom = np.asarray(mass(qd, np.zeros(k)))
        m = np.asarray(batch(np.tile(qd[:, None], (1, vertices.shape[1])), vertices))
        b = np.linalg.solve(m.reshape(n, -1, n).transpose(1, 0, 2), m_nom[None])
        diag = np.diagonal(b, axis1=1, axis2=2)
        lo, hi = np.minimum(lo, diag.min(axis=0)), np.maximum(hi, diag.max(axis=0))
        coupling = np.maximum(coupling, (np.abs(b) * (1 - np.eye(n))).max(axis=0))
    return lo, hi, coupling


def radius(b_lo, coupling) -> float:
    a = np.asarray(coupling, float) * (1 - np.eye(len(b_lo))) / np.asarray(b_lo, float)[:, None]
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def _row(label, bound, sampled):
    ratio = np.asarray(bound, float) / np.asarray(sampled, float)
    print(f"  {label:<18s} " + "  ".join(f"{b:8.4g}/{s:<8.4g}({r:4.2f}x)" for b, s, r in zip(bound, sampled, ratio)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--budgets", type=int, nargs="*", default=[0, mass_ratio.DEFAULT_BUDGET, 32])
    ap.add_argument("--grid", type=int, default=24)
    args = ap.parse_args()
    model = build_model()
    sc = get_scenario("tracking", model.n)
    zero = ModelRegion.uniform(model.n, 0.0, 0.0, 0.0, 0.0)
    model_bounds(model, sc, zero, uncertainty_scale=args.scale, parameter_budget=0, n_samples=0)   # the plan
    t0 = time.perf_counter()
    v_lo, v_hi, v_coupling = vertex_extremes(model, sc, args.scale, args.grid)
    print(f"vertex extremes of B: 2^{3 * model.n} parameter sets x {args.grid} times in "
          f"{time.perf_counter() - t0:.1f} s; sampled small-gain radius {radius(v_lo, v_coupling):.3f}")
    plain = None
    for budget in args.budgets:
        t0 = time.perf_counter()
        mb = model_bounds(model, sc, zero, uncertainty_scale=args.scale, parameter_budget=budget)
        wall = time.perf_counter() - t0
        plain = wall if plain is None else plain
        print(f"budget {budget} parameter sub-boxes: {wall:.1f} s ({wall / plain:.2f} x the first), "
              f"rho {radius(mb.b_lo, mb.coupling):.3f}")
        _row("1 - b-", 1 - mb.b_lo, 1 - v_lo)
        _row("b+ - 1", mb.b_hi - 1, v_hi - 1)
        _row("row max |B_ji|", mb.coupling.max(axis=1), v_coupling.max(axis=1))
        _row("delta_rest", mb.delta_rest, mb.sampled_delta_rest)


if __name__ == "__main__":
    main()
