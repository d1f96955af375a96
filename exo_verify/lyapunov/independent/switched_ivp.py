"""A switched field integrated piece by piece, every switch located as an event, at a given tolerance.

The field ``field(x, signs)`` is smooth while the signs are fixed; sign i is the sign of
``functions[i]`` on the side the state is on.  Each smooth piece is integrated with scipy's RK45
(``rtol``, ``atol``); the crossing of surface i (``signs[i] * functions[i]`` falling through 0) is a
terminal event, located by scipy's root finder on the dense output; there sign i is flipped and
the next piece starts.  Written for :mod:`.witness_replay`; it uses nothing of the package.
"""

from __future__ import annotations

from typing import Callable, List, Sequence, Tuple

import numpy as np
from scipy.integrate import solve_ivp

METHOD = "RK45"


def _events(functions, signs):
    evs = []
    for i, f in enumerate(functions):
        if f is None:
            continue

        def ev(t, x, i=i, f=f):
            return signs[i] * f(x)

        ev.terminal, ev.direction, ev.index = True, -1, i
        evs.append(ev)
    return evs


def integrate(field: Callable, functions: Sequence, x, signs, T: float, rtol: float, atol: float,
              max_switches: int, max_evals: int) -> Tuple[List[float], List[float], List[int], int]:
    """(state at T, signs at T, the surfaces crossed in order, field evaluations) from ``x`` over [0, T].

    ``functions[i]`` None: surface i is not watched (its sign stays).  OverflowError when there are
    more than ``max_switches`` switches (sliding or Zeno behaviour) or ``max_evals`` evaluations."""
    y, signs, tau, order, nfev = np.array(x, float), [float(s) for s in signs], 0.0, [], 0
    evs = _events(functions, signs)

    def rhs(t, z):
        return field(z.tolist(), signs)

    while tau < T:
        sol = solve_ivp(rhs, (tau, T), y, method=METHOD, rtol=rtol, atol=atol, events=evs)
        nfev += sol.nfev
        if sol.status < 0:
            raise OverflowError(f"the integrator stopped: {sol.message}")
        if nfev > max_evals:
            raise OverflowError(f"more than {max_evals} field evaluations")
        tau, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status != 1:
            break
        i = next(ev.index for ev, te in zip(evs, sol.t_events) if len(te))
        signs[i] = -signs[i]
        order.append(i)
        if len(order) > max_switches:
            raise OverflowError(f"more than {max_switches} switches")
    return y.tolist(), signs, order, nfev
