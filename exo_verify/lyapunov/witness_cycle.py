"""The divergence cycle of a witness: a periodic orbit of the projected flow that grows by lambda > 1.

The closed loop under a homogeneous policy is homogeneous of degree -1; in the homogeneous time
tau (dt = N(e) dtau) its field F satisfies F(D_L e) = D_L F(e), D_L e = (L^3 e1, L^2 e2, L e3).  So
if e(T) = D_lambda e(0), then e(m T) = D_lambda^m e(0) for every m: the trajectory diverges when
lambda > 1.  :func:`find_cycle` finds such a cycle from a state the search ended in (already near
the attracting cycle):

1. settle: the return map of the projected flow on the Poincaré surface "the controller's switching
   function (e1, or psi for 3-STA) crosses zero upwards" is iterated from that state, every return
   dilated back to N = 1, until two returns differ by at most SETTLE_TOL (at most MAX_RETURNS);
2. start: the point of the settled orbit a fraction START_FRACTION of the period after the
   surface, dilated to N = 1 (off the switching surfaces, so the replay's first signs are clear);
3. check: CYCLES periods of fixed length T from the start, each from the last one's end dilated to
   N = 1: every one must return within CLOSE_TOL of the start with lambda - 1 >= MIN_EXCESS.

Integration: scipy ``solve_ivp`` DOP853 (rtol 1e-10) in tau, one smooth piece per pair of signs,
the crossings of the switching function and of the policy function located as terminal events.
The recorded lambda is the smallest one of the check, moved towards 1 by LAMBDA_MARGIN of lambda - 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np
from scipy.integrate import solve_ivp

from ..controllers import get_law
from .closed_loop import physical_field
from .witness_policy import CONFIRM_METHOD, dilate, float_gs, g_expr, hom_norm

RTOL, ATOL = 1e-10, 1e-13
SETTLE_TOL, MAX_RETURNS, START_FRACTION, CYCLES = 1e-9, 60, 0.37, 3
CLOSE_TOL, MIN_EXCESS, LAMBDA_MARGIN = 1e-4, 2e-4, 1e-3
MAX_SWITCHES_PER_RETURN, ZENO_COUNT, ZENO_WINDOW = 400, 30, 1e-7
SECTION = "controller switching function (e1 for DIC, psi for 3-STA) crossing zero upwards"


class NoCycle(Exception):
    """No divergence cycle: the message says why."""


@dataclass
class Cycle:
    """The outcome of :func:`find_cycle`: start (on N = 1), period, recorded lambda; reason when none."""

    start: Optional[list]
    period_tau: float
    lam: float
    switches: int
    reason: str
    lambdas: List[float] = field(default_factory=list)

    @property
    def found(self) -> bool:
        return self.start is not None

    def record(self) -> dict:
        return {"start": list(self.start), "period_tau": self.period_tau, "lambda": self.lam, "cycles": CYCLES,
                "section": SECTION}


class _Flow:
    """The closed loop under one policy, integrated piece by piece between located switches."""

    def __init__(self, controller, gains, delta, p, max_evals):
        self.c, self.k, self.delta, self.p = controller, {n: float(gains[n]) for n in ("k1", "k2", "k3")}, delta, p
        self.law, self.constant, self.evals, self.max_evals = get_law(controller), not any(p[:4]), 0, max_evals

    def signs(self, y) -> list:
        s, g = float_gs(self.c, list(y), self.k, self.p)
        return [1.0 if s >= 0 else -1.0, 1.0 if g >= 0 else -1.0]

    def _events(self, sig):
        def ev_c(t, x):
            return sig[0] * float(self.law.switching(x[0], x[1], self.k))

        def ev_p(t, x):
            return sig[1] * float(g_expr(self.c, x, self.k, self.p))

        for ev in (ev_c, ev_p):
            ev.terminal, ev.direction = True, -1
        return [ev_c] if self.constant else [ev_c, ev_p]

    def advance(self, y, sig, duration=None):
        """(tau taken, state, signs, switches) over ``duration``, or (duration None) up to the upward
        crossing of the controller's surface.  NoCycle on budget, integrator failure or Zeno."""
        sig, tau, y, times = list(sig), 0.0, np.array(y, float), []
        evs = self._events(sig)

        def rhs(t, x):
            x = x.tolist()
            n = max(abs(x[0]) ** (1 / 3), abs(x[1]) ** 0.5, abs(x[2]))
            return [n * v for v in physical_field(self.c, x, self.k, sig[0], self.delta * sig[1])]

        while duration is None or tau < duration:
            end = tau + (duration - tau if duration is not None else 1e3)
            sol = solve_ivp(rhs, (tau, end), y, method=CONFIRM_METHOD, rtol=RTOL, atol=ATOL, events=evs)
            self.evals += sol.nfev
            if sol.status < 0 or self.evals > self.max_evals:
                raise NoCycle(f"integration stopped ({sol.message}; {self.evals} field evaluations)")
            tau, y = float(sol.t[-1]), sol.y[:, -1].copy()
            if sol.status != 1:
                if duration is None:
                    raise NoCycle("no return to the section within tau 1000")
                break
            i = next(j for j, te in enumerate(sol.t_events) if len(te))
            sig[i] = -sig[i]
            times.append(tau)
            if len(times) > MAX_SWITCHES_PER_RETURN or (
                    len(times) >= ZENO_COUNT and times[-1] - times[-ZENO_COUNT] < ZENO_WINDOW):
                raise NoCycle(f"switches accumulate ({len(times)} in one return): sliding / Zeno")
            if duration is None and i == 0 and sig[0] > 0:
                break
        return tau, y, sig, len(times)


def _projected(y) -> np.ndarray:
    return dilate(y, 1.0 / hom_norm(y))


def _settle(flow, y):
    """(state on the section and N = 1, signs, period) once two returns agree to SETTLE_TOL."""
    sig = flow.signs(y)
    _, y, sig, _ = flow.advance(_projected(y), sig)
    y = _projected(y)
    for _ in range(MAX_RETURNS):
        T, y1, sig, _ = flow.advance(y, sig)
        y1 = _projected(y1)
        gap = float(np.max(np.abs(y1 - y)))
        y = y1
        if gap <= SETTLE_TOL:
            return y, sig, T
    raise NoCycle(f"the projected trajectory does not settle on a cycle: returns still differ by {gap:.2g} "
                  f"after {MAX_RETURNS}")


def _check(flow, start, T):
    """(lambda per check cycle, switches per cycle) of CYCLES periods from ``start``."""
    lams, x, sig, switches = [], start, flow.signs(start), 0
    for _ in range(CYCLES):
        _, y, sig, switches = flow.advance(x, sig, T)
        lams.append(float(hom_norm(y)))
        x = _projected(y)
        gap = float(np.max(np.abs(x - start)))
        if gap > CLOSE_TOL:
            raise NoCycle(f"the state after one period returns {gap:.2g} from the start (<= {CLOSE_TOL:g} needed)")
    return lams, switches


def find_cycle(controller: str, gains: dict, delta: float, p, e0, max_evals: int = 400_000) -> Cycle:
    """The divergence cycle near the trajectory from ``e0`` under policy ``p`` (physical units)."""
    flow = _Flow(controller, gains, float(delta), [float(v) for v in p], max_evals)
    try:
        y, sig, T = _settle(flow, e0)
        _, y, _, _ = flow.advance(y, sig, START_FRACTION * T)
        start = _projected(y)
        lams, switches = _check(flow, start, T)
    except NoCycle as exc:
        return Cycle(None, 0.0, 0.0, 0, str(exc))
    lam = min(lams)
    if lam - 1 < MIN_EXCESS:
        return Cycle(None, T, lam, switches, f"lambda per cycle {lam:.6g}: not above 1 + {MIN_EXCESS:g}")
    why = (f"cycle of period tau {T:.6g}: N grows by lambda = {lam:.6g} per cycle ({switches} switches), "
           f"the projected state returns within {CLOSE_TOL:g} over {CYCLES} cycles")
    return Cycle([float(v) for v in start], T, 1 + (lam - 1) * (1 - LAMBDA_MARGIN), switches, why, lams)
