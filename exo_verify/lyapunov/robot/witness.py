"""A refutation at robot level needs a witness: a closed-loop simulation of the robot that diverges.

:func:`find_witness` runs the scenario's closed loop (the simulator of :mod:`exo_verify.simulate`,
the same controller code) at 10 kHz on the nominal plant and on plants drawn from the uncertainty
block scaled as in the verdict (seeds 0, 1, ...), from the scenario's initial state with the
integral state at zero.  A run diverges when its state stops being finite or its largest error
over the last second exceeds both 1 rad and twice the initial error.  The first diverging run is
returned with its plant, seed and initial state; none diverging says nothing about stability.
"""

from __future__ import annotations

import numpy as np

#: sample period (s) and length (s) of the witness runs; sampled plants tried besides the nominal one
WITNESS_H, WITNESS_DURATION, WITNESS_PLANTS = 1e-4, 9.99, 4   # < 10^5 steps: CasADi builds it fast


def _plant(model, scale: float, seed: int):
    if seed < 0 or scale == 0:
        return model.p_nominal.copy(), "the nominal plant"
    u = np.random.default_rng(seed).uniform(-1, 1, 3 * model.n) * scale
    return model.perturbed_parameters(u), f"a plant drawn from the uncertainty block x {scale:g} (seed {seed})"


def _diverged(r) -> bool:
    e = r.q - r.q_d
    if not (np.all(np.isfinite(e)) and np.all(np.isfinite(r.tau))):
        return True
    tail = r.t >= r.t[-1] - 1.0
    e0 = float(np.max(np.abs(e[0])))
    return float(np.max(np.abs(e[tail]))) > max(1.0, 2.0 * e0)


def find_witness(model, gainset, scenario, scale: float, compensation: bool = False, disturbance: bool = True,
                 plants: int = WITNESS_PLANTS) -> dict:
    """{"diverged": bool, "summary": str, ...}: the first diverging run, or the runs tried."""
    from ...simulate.loop import LoopOptions, simulate

    opts = LoopOptions(h=WITNESS_H, compensation=compensation, disturbance=disturbance)
    tried = []
    for seed in [-1] + list(range(plants if scale > 0 else 0)):
        p, desc = _plant(model, scale, seed)
        r = simulate(model, scenario, gainset.controller, gainset.gains, p, WITNESS_DURATION, opts)
        if _diverged(r):
            return {"diverged": True, "plant": desc, "seed": None if seed < 0 else seed,
                    "initial_state": {"q": scenario.q0.tolist(), "dq": scenario.dq0.tolist(), "L": [0.0] * model.n},
                    "summary": (f"the closed loop at {1 / WITNESS_H:g} Hz on {desc}, from the scenario's initial "
                                f"state with L(0) = 0, diverges within {WITNESS_DURATION:g} s")}
        tried.append(desc)
    return {"diverged": False, "tried": tried,
            "summary": (f"no divergence in {len(tried)} closed-loop runs at {1 / WITNESS_H:g} Hz "
                        f"({WITNESS_DURATION:g} s each: {', '.join(tried)}); says nothing about stability")}
