"""Helpers of the robot cross-checks: random states, batch evaluation, relative errors (test-only)."""

from __future__ import annotations

import numpy as np


def batch(f, *cols):
    """Evaluate a casadi.Function on rows of states with Function.map (one call), rows out."""
    out = np.array(f.map(cols[0].shape[0])(*[c.T for c in cols]))
    return out


def rel_err(ours, ref) -> float:
    """max |ours - ref| / max |ref| (ref not all zero), one state."""
    ours, ref = np.asarray(ours, float), np.asarray(ref, float)
    scale = np.abs(ref).max()
    return float(np.abs(ours - ref).max() / (scale if scale > 0 else 1.0))


def compare(model, ref, n_states: int = 1000, seed: int = 0, q_range=np.pi, skip=()) -> dict:
    """Max relative error of M, C, G, inverse and forward dynamics against ``ref`` over random states."""
    rng = np.random.default_rng(seed)
    n = model.n
    qs = rng.uniform(-q_range, q_range, (n_states, n))
    dqs, ddqs, taus = (rng.uniform(-2, 2, (n_states, n)) for _ in range(3))
    M = batch(model.M, qs).T.reshape(n_states, n, n)
    C = batch(model.C, qs, dqs).T.reshape(n_states, n, n)
    G = batch(model.G, qs).T
    tau = batch(model.inverse_dynamics, qs, dqs, ddqs).T
    ddq = batch(model.forward_dynamics, qs, dqs, taus).T
    worst = {"M": 0.0, "C": 0.0, "G": 0.0, "inverse_dynamics": 0.0, "forward_dynamics": 0.0}
    for k in range(n_states):
        q, dq = qs[k], dqs[k]
        worst["M"] = max(worst["M"], rel_err(M[k], ref.M(q)))
        if "C" not in skip:   # casadi is column-major: the reshape gives C^T
            worst["C"] = max(worst["C"], rel_err(C[k].T, ref.C(q, dq)))
        worst["G"] = max(worst["G"], rel_err(G[k], ref.G(q)))
        worst["inverse_dynamics"] = max(worst["inverse_dynamics"],
                                        rel_err(tau[k], ref.inverse_dynamics(q, dq, ddqs[k])))
        worst["forward_dynamics"] = max(worst["forward_dynamics"],
                                        rel_err(ddq[k], ref.forward_dynamics(q, dq, taus[k])))
    return worst
