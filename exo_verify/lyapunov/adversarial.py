"""Adversarial simulation of the scalar error system (refutation of a gain set).

When a gain set is not certified, the family may be too small, or the closed loop may
not converge at all.  This module simulates the per-joint error system
(:func:`exo_verify.lyapunov.closed_loop.physical_field`: ``e2' = u0(e1, e2) + e3``,
``e3' = -k3 sign(s) + d``) under
disturbance derivatives ``d = +/-Delta * sign(y)`` for y in {e1, e2, e3, s}, constant
``d = +/-Delta`` and ``d = 0`` (a set that fails with d = 0 is not even nominally stable),
from several initial states.

Explicit Euler with a *homogeneous* step ``dt = h * N(e)``, ``N(e) = max(|e1|^(1/3),
|e2|^(1/2), |e3|)``: the closed loop is homogeneous of degree -1 under the dilation
(s^3, s^2, s) with time scaled by s, so this step is the same relative resolution at every
scale (h = 1e-4 of the local time scale; 10^6 steps cover about 100 local time units; halving h
changes nothing visible on the cases in the tests).  Only a trajectory whose N grows by an
order of magnitude and keeps growing counts as diverging: the verdict "refuted" names the
policy and the initial state.  This is simulation evidence, not a proof of instability.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import casadi as ca
import numpy as np

from ..controllers import get_law
from .closed_loop import physical_field

POLICIES = [("0 (no disturbance)", (0, 0, 0, 0, 0)),
            ("+Delta*sign(e1)", (1, 0, 0, 0, 0)), ("-Delta*sign(e1)", (-1, 0, 0, 0, 0)),
            ("+Delta*sign(e2)", (0, 1, 0, 0, 0)), ("-Delta*sign(e2)", (0, -1, 0, 0, 0)),
            ("+Delta*sign(e3)", (0, 0, 1, 0, 0)), ("-Delta*sign(e3)", (0, 0, -1, 0, 0)),
            ("+Delta*sign(s)", (0, 0, 0, 1, 0)), ("-Delta*sign(s)", (0, 0, 0, -1, 0)),
            ("+Delta", (0, 0, 0, 0, 1)), ("-Delta", (0, 0, 0, 0, -1))]
INITIAL_STATES = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, -1.0)]


@dataclass
class RefuteResult:
    refuted: bool
    policy: Optional[str]
    initial_state: Optional[list]        # (e1, e2, e3) at the start
    ratio: float                         # N(end) / N(start) of the worst trajectory
    n_trajectories: int
    steps: int
    basis: str

    def summary(self, state_factor: float = 1.0) -> str:
        """One line; ``state_factor`` maps the simulated initial state to the caller's units
        (the verifier simulates at Delta = 1 and passes Delta: e = Delta * z)."""
        if self.refuted:
            e0 = [round(v * state_factor, 6) for v in self.initial_state]
            return (f"refuted by simulation: d f/dt = {self.policy} from e = {e0} "
                    f"diverges (N_end/N_0 = {self.ratio:.3g} after {self.steps} homogeneous Euler steps)")
        return f"no divergence found ({self.n_trajectories} adversarial trajectories, {self.steps} steps each)"


_STEP = {}


def step_function(controller: str, chunk: int) -> ca.Function:
    """``chunk`` Euler steps of the error system: (e[3], k[3], c[5], delta, h) -> e[3]."""
    key = (controller, chunk)
    if key in _STEP:
        return _STEP[key]
    law = get_law(controller)
    e, k, c = ca.SX.sym("e", 3), ca.SX.sym("k", 3), ca.SX.sym("c", 5)
    delta, h = ca.SX.sym("delta"), ca.SX.sym("h")
    g = {"k1": k[0], "k2": k[1], "k3": k[2]}
    sw = law.switching(e[0], e[1], g)
    d = delta * (c[0] * ca.sign(e[0]) + c[1] * ca.sign(e[1]) + c[2] * ca.sign(e[2]) + c[3] * ca.sign(sw) + c[4])
    rhs = ca.vertcat(*physical_field(controller, e, g, ca.sign(sw), d))
    N = ca.fmax(ca.fmax(ca.fabs(e[0]) ** (1.0 / 3.0), ca.sqrt(ca.fabs(e[1]))), ca.fabs(e[2]))
    one = ca.Function("euler", [e, k, c, delta, h], [e + h * N * rhs])
    fold = one.fold(chunk)
    ins = [ca.MX.sym(n, sz) for n, sz in (("e", 3), ("k", 3), ("c", 5), ("delta", 1), ("h", 1))]
    out = fold(ins[0], *[ca.repmat(a, 1, chunk) for a in ins[1:]])
    acc = ca.Function("euler_chunk", ins, [out], ["e", "k", "c", "delta", "h"], ["e_next"])
    _STEP[key] = acc
    return acc


def _compiled(controller: str, chunk: int, batch: int):
    f = step_function(controller, chunk).map(batch)
    ins = f.mx_in()
    f = ca.Function(f"refute_{controller}_{chunk}_{batch}", ins, f.call(ins),
                    ["e", "k", "c", "delta", "h"], ["e_next"])
    try:
        from ..compile_cache import compile_functions
        return compile_functions([f], name=f"refute_{controller}")[f.name()]
    except Exception:  # no compiler: the CasADi virtual machine is slower but exact
        return f


def hom_norm(E: np.ndarray) -> np.ndarray:
    return np.max(np.vstack([np.abs(E[0]) ** (1 / 3), np.sqrt(np.abs(E[1])), np.abs(E[2])]), axis=0)


def refute(controller: str, gains: dict, delta: float, h: float = 1e-4, steps: int = 1_000_000,
           chunk: int = 50_000, shrink: float = 1e-3, grow: float = 10.0) -> RefuteResult:
    """Simulate every (policy, initial state) pair; see the module docstring.

    A trajectory *diverges* when N ends above ``grow`` * N0 and is still growing (N at the
    end above twice N at half the horizon), or exceeds 1e3 * N0 at a chunk end.  Stable sets
    can show large transients and, when k3 is close to Delta, very slow convergence: neither
    is divergence, so "did not converge yet" is never reported as a refutation.
    """
    law = get_law(controller)
    k = np.array([gains[n] for n in law.gain_names], float)
    pols = [p for p in POLICIES if controller != "dic" or "sign(s)" not in p[0]]
    cases = [(p, x0) for p in pols for x0 in INITIAL_STATES]
    B = len(cases)
    f = _compiled(controller, chunk, B)
    E = np.array([x0 for _, x0 in cases], float).T
    C = np.array([p[1] for p, _ in cases], float).T
    N0 = hom_norm(E)
    history = []
    done = 0
    blown = np.zeros(B, bool)
    while done < steps:
        E = np.array(f(E, np.tile(k[:, None], (1, B)), C, delta, h))
        done += chunk
        N = hom_norm(E)
        N = np.where(np.isfinite(N), N, np.inf)
        history.append(N)
        blown |= N > 1e3 * N0
        E[:, blown] = 0.0                      # decided; keep the numbers finite
        if np.all(blown | (N < shrink * N0)):
            break
    H = np.array(history)
    mid = H[len(H) // 2 - 1] if len(H) > 1 else N0
    growing = (H[-1] > grow * N0) & (H[-1] > 2 * mid)
    bad = blown | growing
    ratio = np.where(blown, np.inf, H[-1] / N0)
    basis = (f"{B} trajectories, homogeneous explicit Euler h={h:g}, {done} steps; diverging means N above "
             f"{grow:g} N0 and still growing")
    if np.any(bad):
        i = int(np.argmax(np.where(bad, np.where(np.isfinite(ratio), ratio, 1e300), -np.inf)))
        (pname, _), x0 = cases[i]
        return RefuteResult(True, pname, list(x0), float(ratio[i]), B, done, basis)
    return RefuteResult(False, None, None, float(np.nanmax(ratio)), B, done, basis)
