"""Model bounds of the robot-level error system: bound against sampled growth over the region.

For each uncertainty scale and region, prints per joint the growth of the delta_rest bound over
the zero-region bound, the growth of the sampled maximum over the zero-region sampled maximum, and
their ratio; also B's lower end and the largest coupling against samples, and the seconds of the
call (the plan, made once per scale, is reported separately).

Two sampled maxima (lower estimates of the true maximum, never bounds):
  random  ModelBounds.sampled_delta_rest (n_samples random points, half of the coordinates at vertices);
  vertex  at every point of a time grid, the vertex of the region that maximises the first-order
          Taylor polynomial of delta_rest_j (signs of its gradient in e1, e2, e3, u0 and the
          parameter factors), evaluated exactly in floats; the maximum over the grid.
The ratio is taken against the larger of the two.

    python benchmarks/bench_model_bounds.py [--scales 0 0.1 1] [--grid 2048] [--budget 256]
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

from exo_verify.lyapunov.robot.model_bounds import ModelRegion, model_bounds
from exo_verify.lyapunov.robot.model_leaves import sample_function
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import build_model

REGIONS = [
    (1e-3, 0, 0, 0), (1e-2, 0, 0, 0), (0, 1e-2, 0, 0), (0, 1e-1, 0, 0), (1e-3, 1e-2, 0, 0),
    (1e-2, 1e-1, 0, 0), (0, 0, 10, 10), (1e-3, 1e-2, 10, 10), (1e-2, 1e-1, 10, 10),
]


class VertexSampler:
    """The 'vertex' sampled maximum of the module docstring."""

    def __init__(self, model, scenario, compensation: bool, disturbance: bool, grid: int):
        n = model.n
        f = sample_function(model, scenario, compensation, disturbance, True)
        t = ca.SX.sym("t")
        e1, e2, e3, u0, u = (ca.SX.sym(k, m) for k, m in (("e1", n), ("e2", n), ("e3", n), ("u0", n), ("u", 3 * n)))
        _, d = f(t, t, e1, e2, e3, u0, u)
        x = ca.vertcat(e1, e2, e3, u0, u)
        self.n = n
        self.grad = ca.Function("grad", [t, x], [d, ca.jacobian(d, x)]).map(grid)
        self.value = ca.Function("value", [t, x], [d]).map(grid * n)
        self.t = np.linspace(0.0, scenario.period, grid, endpoint=False)

    def __call__(self, region, scale: float) -> np.ndarray:
        n, g = self.n, len(self.t)
        half = np.concatenate([*(np.asarray(h, float) for h in region), np.full(3 * n, scale)])
        _, jac = self.grad(self.t[None], np.zeros((len(half), g)))
        jac = np.asarray(jac).reshape(n, g, len(half))           # [joint, time, variable]
        vertices = np.sign(jac) * half                                        # per joint and time
        pts = vertices.transpose(2, 0, 1).reshape(len(half), n * g)
        both = []
        for sign in (1.0, -1.0):
            d = np.asarray(self.value(np.tile(self.t, n)[None], sign * pts)).reshape(n, n, g)
            both.append(np.abs(d[np.arange(n), np.arange(n)]).max(axis=1))     # joint j at its own vertex
        return np.maximum(*both)


def _row(label, bound, sampled):
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(sampled > 1e-9, bound / sampled, np.inf)
    fmt = "  ".join(f"{b:9.3g}/{s:<8.3g}({r:5.1f}x)" for b, s, r in zip(bound, sampled, ratio))
    print(f"  {label:<30s} {fmt}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scales", type=float, nargs="*", default=[0.0, 0.1])
    ap.add_argument("--grid", type=int, default=2048)
    ap.add_argument("--budget", type=int, default=256)
    ap.add_argument("--compensation", action="store_true")
    ap.add_argument("--no-disturbance", action="store_true")
    args = ap.parse_args()
    model = build_model()
    scenario = get_scenario("tracking", model.n)
    flags = dict(compensation=args.compensation, disturbance=not args.no_disturbance)
    vertex = VertexSampler(model, scenario, args.compensation, not args.no_disturbance, args.grid)
    print("growth of delta_rest over the zero region, per joint: bound/sampled(ratio)")
    for scale in args.scales:
        t0 = time.perf_counter()
        zero = model_bounds(model, scenario, ModelRegion.uniform(model.n, 0, 0, 0, 0), uncertainty_scale=scale,
                            budget=args.budget, **flags)
        zv = vertex([np.zeros(model.n)] * 4, scale)
        z_samp = np.maximum(zero.sampled_delta_rest, zv)
        print(f"\nscale {scale:g}: first call {time.perf_counter() - t0:.1f} s (plan {zero.seconds['plan']:.1f} s, "
              f"{zero.n_boxes} time boxes)")
        _row("zero region: bound/sampled", zero.delta_rest, z_samp)
        print(f"  {'':30s} b_lo {np.round(zero.b_lo, 4).tolist()} (sampled {np.round(zero.sampled_b_lo, 4).tolist()})")
        for reg in REGIONS:
            region = ModelRegion.uniform(model.n, *reg)
            r = model_bounds(model, scenario, region, uncertainty_scale=scale, budget=args.budget, **flags)
            sampled = np.maximum(r.sampled_delta_rest, vertex(region.arrays(model.n), scale))
            label = f"e1 {reg[0]:g} e2 {reg[1]:g} e3 {reg[2]:g} u0 {reg[3]:g}"
            _row(label, r.delta_rest - zero.delta_rest, np.maximum(sampled - z_samp, 0.0))
            coup = f"coupling {r.coupling.max():.3g}/{r.sampled_coupling.max():.3g}" if scale else ""
            print(f"  {'':30s} {r.seconds['total']:.2f} s/call (leaves {r.seconds['leaves']:.2f}, algebra "
                  f"{r.seconds['algebra']:.2f}); b_lo {np.round(r.b_lo, 4).tolist()} {coup}")


if __name__ == "__main__":
    main()
