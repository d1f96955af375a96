"""The claims of a proven robot-level verdict, derived from its premises (docs/robot_level.md, 5-7).

One code path serves ``exo-verify robot``, which records the claims in its certificate, and
``exo-verify check``, which re-derives them from the certificate's premises and the re-proven
quantities and compares (:func:`compare`):

* :func:`region_of_attraction`: per joint the box |e1| <= E1, |e2| <= E2, |e3| <= E3 of initial
  errors inside W <= c, from the level c, the weights lambda_j s_j, the exact coefficients of V_j,
  the gains and the sections (deterministic: the same inputs give the same floats);
* :func:`rate_and_settling_time`: kappa = min_j kappa_j (lambda_j s_j)^(1/m) and T = m c^(1/m) / kappa,
  from the rates kappa_j of the joint proofs.

**The comparison rule** (:func:`compare`).  A recorded claim is never accepted beyond what the
premises give: a region bound or a rate above the re-derived value, or a T below it, is rejected
whatever the difference (no tolerance on that side).  A recorded value on the safe side within
the relative tolerance :data:`REL_TOL` of the re-derived one is *confirmed* (on the same software
the two are equal bit for bit); one further on the safe side (a smaller region, a smaller rate, a
longer T) is *accepted as conservative*, and the re-derived value is reported beside it.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np

from .joint_proof import v_upper_on_box
from .region import root_upper

#: the reported region of attraction: e3 radius as a share of the section scale, and bisection steps
E3_SHARE, BOX_STEPS = 0.01, 30
#: relative tolerance under which a recorded claim on the safe side counts as equal to the re-derived one
REL_TOL = 1e-9
#: the claims of the region, per joint
REGION_KEYS = ("e1_max", "e2_max", "e3_max")


def region_of_attraction(controller: str, gains: Sequence[dict], terms: Sequence, coefficients: Sequence,
                         sections: Sequence, lam_s: Sequence[Fraction], c) -> dict:
    """The region of attraction (``{"e1_max": [...], "e2_max": [...], "e3_max": [...]}``): per joint the
    box of signed-root radii t (a1, a2, a3 E3_SHARE) ((a1, a2, a3) the joint's section) with the largest t
    (bisection) for which the interval bound of lambda_j s_j V_j on the box stays below c / n; the whole
    box then lies in W <= c.  For 3-STA the e2 range is the psi range less k2 E1^(2/3)."""
    n = len(sections)
    out = {k: [] for k in REGION_KEYS}
    for j in range(n):
        shape = np.array(sections[j], float) * np.array([1.0, 1.0, E3_SHARE])
        good = _largest_scale(controller, gains[j], terms[j], coefficients[j], shape,
                              Fraction(c) / (n * Fraction(lam_s[j])))
        x = good * shape * (1 - 1e-12)
        e1, x2, e3 = x[0] ** 3, x[1] ** 2, x[2]
        if controller == "3sta":   # |e2| + k2 |e1|^(2/3) <= |psi| keeps the (e1, e2) box inside
            x2 = max(0.0, x2 - gains[j]["k2"] * e1 ** (2.0 / 3.0) * (1 + 1e-9))
        out["e1_max"].append(float(e1 * (1 - 1e-12)))
        out["e2_max"].append(float(x2 * (1 - 1e-12)))
        out["e3_max"].append(float(e3))
    return out


def _largest_scale(controller, gains, terms, coefficients, shape, share) -> float:
    """The largest t found (doubling, then BOX_STEPS bisections) with V <= share on the box t * shape."""
    def inside(t):
        return v_upper_on_box(controller, gains, terms, coefficients, t * shape) <= share

    good, bad = 0.0, 1.0
    while inside(bad):
        good, bad = bad, 2 * bad
    for _ in range(BOX_STEPS):
        mid = 0.5 * (good + bad)
        if inside(mid):
            good = mid
        else:
            bad = mid
    return good


def rate_and_settling_time(kappas: Sequence[float], lam_s: Sequence[Fraction], m: int, c) -> tuple:
    """(kappa, T): W' <= -kappa W^((m-1)/m) with kappa = min_j kappa_j (lambda_j s_j)^(1/m) (shaded
    down by 1e-12), and T = m c^(1/m) / kappa rounded up (docs/robot_level.md, section 4)."""
    kappa = min(k * (float(ls) ** (1.0 / m)) * (1 - 1e-12) for k, ls in zip(kappas, lam_s))
    return kappa, float(np.nextafter(m * root_upper(Fraction(c), m) / kappa, np.inf))


@dataclass(frozen=True)
class Comparison:
    """A recorded claim against its re-derived value: status "confirmed", "conservative" or "rejected"."""

    claim: str
    recorded: float
    rederived: float
    status: str
    unsafe: str     # what a rejected value is: "larger" or "shorter"
    note: str = ""  # what else the re-derivation found (printed after the verdict on the claim)

    @property
    def accepted(self) -> bool:
        return self.status != "rejected"

    def text(self) -> str:
        rec, red = repr(float(self.recorded)), repr(float(self.rederived))
        note = f" {self.note}" if self.note else ""
        if self.status == "confirmed":
            return f"claim {self.claim} = {rec}: CONFIRMED (re-derived {red}){note}"
        if self.status == "conservative":
            return f"claim {self.claim} = {rec}: ACCEPTED as conservative; the premises give {red}{note}"
        return f"claim {self.claim}: REJECTED: recorded {rec} is {self.unsafe} than the {red} the premises give{note}"


def compare(claim: str, recorded, rederived, upper: bool) -> Comparison:
    """Compare by the rule of the module docstring; ``upper``: the claim is an upper bound the premises
    must give (a region bound, a rate: recorded <= re-derived), else a lower bound (T: recorded >=
    re-derived)."""
    rec, red = float(recorded), float(rederived)
    safe = rec <= red if upper else rec >= red
    if not safe or not np.isfinite(rec):
        status = "rejected"
    elif abs(rec - red) <= REL_TOL * abs(red):
        status = "confirmed"
    else:
        status = "conservative"
    return Comparison(claim, rec, red, status, "larger" if upper else "shorter")
