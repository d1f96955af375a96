"""Branch and bound over the homogeneous section: the interval proof of V > 0 and V-dot < 0.

:func:`prove` proves, for exactly the given rational coefficients, that ``V = sum_i c_i T_i``
satisfies V >= v_min > 0 and max over |df/dt| <= Delta of V-dot <= vdot_max < 0 on the whole
section max(|e1/D|^(1/3), |x2/D|^(1/2), |e3/D|) = 1, D = Delta (:func:`section`).  Both error
systems are homogeneous of degree -1 with weights (3, 2, 1) and V is homogeneous of a degree
m > 0, so the bounds extend to the whole state space by dilation: V is positive definite and
dV/dt <= -kappa V^((m-1)/m) with kappa > 0, which gives finite-time stability.

The section's six faces are boxes in x (signed roots); each is split into its sign orthants, so
no box straddles a coordinate plane.  A box is proven when lower(V) > 0 and upper(worst V-dot)
< 0 (:mod:`.enclosure`); otherwise its widest side is halved.  The proof fails at once when a
box centre, evaluated as a degenerate interval, rigorously has V <= 0 or worst-case V-dot >= 0
(a counterexample), when a box narrower than ``min_width`` stays undecided, or when the box
budget is spent.  The budget is work done (boxes and resolution), so the same input gives the
same verdict on any machine; an optional wall-time limit is only a safety net, and a verdict
reached by it says so.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from fractions import Fraction
from itertools import product
from typing import Mapping, Optional, Sequence

import numpy as np

from ...defaults import PROOF_BATCH, PROOF_MAX_BOXES, PROOF_MIN_WIDTH, PROOF_SPLIT
from ...errors import InputError
from ..closed_loop import CONTROLLERS
from ..terms import WEIGHTS, Term
from . import natural_c
from .enclosure import Evaluator
from .field import NotProvable, derive
from .tree import SplitTree


@dataclass
class ProofResult:
    """Outcome of :func:`prove`.

    proven: bool; v_min: proven lower bound of V on the section; vdot_max: proven upper bound of
    the worst-case V-dot there (both NaN when the proof stopped before bounding); margin =
    min(v_min, -vdot_max) (> 0 iff proven); n_boxes: boxes examined; seconds: wall time;
    reason: what the verdict rests on, or why it failed; failing_box: None or 3 [lo, hi] pairs in
    the controller's coordinates (DIC: e1, e2, e3; 3-STA: e1, psi, e3); tree: for a proven result
    the proof itself, ``{"section": x half-widths (3), "half": only the faces x_k = +a_k,
    "roots": one :class:`~.tree.SplitTree` string per initial box}``, else None.
    """

    proven: bool
    v_min: float
    vdot_max: float
    margin: float
    n_boxes: int
    seconds: float
    reason: str
    failing_box: list | None = None
    tree: dict | None = None


@dataclass(frozen=True)
class ProofBudget:
    """Work a proof may do: boxes examined, smallest box side (relative to the section), and an
    optional wall-time safety net in seconds (None: off; a verdict reached by it says so)."""

    max_boxes: int = PROOF_MAX_BOXES
    min_width: float = PROOF_MIN_WIDTH
    time_limit: Optional[float] = None

    def describe(self) -> str:
        net = "" if self.time_limit is None else f", wall-time safety net {self.time_limit:g} s"
        return f"at most {self.max_boxes} boxes, resolution {self.min_width:g}{net}"


def initial_boxes(half: bool = False, section_box=(1.0, 1.0, 1.0)):
    """The six faces of the section box, each split into its 4 sign orthants: u boxes and side signs.

    ``section_box = (a, b, c)`` gives the box max(|x1|/a, |x2|/b, |x3|/c) = 1 in x.  In x the dilation
    of the homogeneous system is x -> t x, so every such box meets every dilation orbit exactly
    once: any positive (a, b, c) is a valid section and a proof on it covers the whole state space.
    Face k (|x_k| = 1) with its two signs and the 4 orthants of the other two coordinates gives
    3 * 8 = 24 boxes.  With ``half`` only the faces x_k = +1 are kept (12 boxes): enough when
    V(-e) = V(e), because the fields are odd, so the worst-case V-dot is even as well.
    """
    lo, hi, sg = [], [], []
    for k in range(3):
        for signs in product((1, -1), repeat=3):
            if half and signs[k] < 0:
                continue
            a = [0.0, 0.0, 0.0]
            b = [float(v) for v in section_box]
            a[k] = b[k]
            lo.append(a)
            hi.append(b)
            sg.append(signs)
    return np.array(lo), np.array(hi), np.array(sg, dtype=np.int64)


def is_even(terms, coeffs) -> bool:
    """True when every active term is even under e -> -e (an even number of signed factors)."""
    return all(sum(1 for p, k in zip(t.powers, t.kinds) if k == "sgn" and p > 0) % 2 == 0
               for t, c in zip(terms, coeffs) if c != 0)


def to_e_box(lo, hi, signs) -> list:
    """A u box with side signs as 3 [lo, hi] pairs in the controller's coordinates."""
    box = []
    for j in range(3):
        r = WEIGHTS[j]
        a, b = float(lo[j]) ** r, float(hi[j]) ** r
        box.append([a, b] if signs[j] > 0 else [-b, -a])
    return box


def _exact(x, name: str) -> Fraction:
    if isinstance(x, bool) or not isinstance(x, (int, float, Fraction)):
        raise InputError(f"{name} must be a number, got {x!r}")
    if isinstance(x, float) and not math.isfinite(x):
        raise InputError(f"{name} must be finite, got {x!r}")
    return Fraction(x)


def validate(controller, gains, delta, terms, coeffs) -> list:
    """The coefficients as Fractions; InputError naming the first problem of the input."""
    if controller not in CONTROLLERS:
        raise InputError(f"unknown controller '{controller}' for the interval proof: choose dic or 3sta")
    if not isinstance(gains, Mapping) or set(gains) != {"k1", "k2", "k3"}:
        raise InputError(f"gains must have exactly the keys k1, k2, k3, got "
                         f"{sorted(gains) if isinstance(gains, Mapping) else gains!r}")
    for k in ("k1", "k2", "k3"):
        if _exact(gains[k], f"gain {k}") <= 0:
            raise InputError(f"gain {k} must be positive, got {gains[k]!r}")
    if _exact(delta, "delta") <= 0:
        raise InputError(f"delta must be positive, got {delta!r}")
    if len(terms) != len(coeffs) or not terms:
        raise InputError(f"need one coefficient per term (got {len(terms)} terms, {len(coeffs)} coefficients)")
    for i, t in enumerate(terms):
        if not isinstance(t, Term):
            raise InputError(f"term {i + 1} is not a Term")
    out = []
    for i, c in enumerate(coeffs):
        if isinstance(c, bool) or not isinstance(c, (int, Fraction, float)):
            raise InputError(f"coefficient {i + 1} must be an exact rational, got {c!r}")
        out.append(_exact(c, f"coefficient {i + 1}"))
    return out


def section(delta: float) -> tuple:
    """The section box of the proof for ``delta``: x half-widths (Delta^(1/3), Delta^(1/2), Delta).

    It is the image of the homogeneous unit cube of the problem normalised to Delta = 1 (e = Delta z),
    where the search balances V, so proven margins do not shrink with Delta.  The floats are whatever
    they round to: any positive half-widths give a valid section (see :func:`initial_boxes`).
    """
    d = float(delta)
    return (d ** (1.0 / 3.0), d ** 0.5, d)


#: the rules that choose the side along which an undecided box is halved (:meth:`BoxSearch.split`)
SPLIT_RULES = ("widest", "smear")


def check_split(split: str) -> str:
    """``split`` when it names a rule of :data:`SPLIT_RULES`, else InputError."""
    if split not in SPLIT_RULES:
        raise InputError(f"unknown split rule {split!r} for the interval proof: choose one of {', '.join(SPLIT_RULES)}")
    return split


class BoxSearch:
    """State of one branch and bound: the stack of undecided boxes and the bounds proven so far.

    ``split``: "widest" halves a box along its widest side; "smear" along the side u_j of largest
    max |dP/du_j| * w_j over V and the W polynomials of the box (the enclosures of the derivatives
    the mean-value form already computes: the side along which the polynomials vary most), among
    the sides at least ``min_width`` wide; a box where that measure is 0 on all of them is halved
    along its widest side.  Either rule gives a valid proof (the checker replays whichever side
    each node was halved along); the smear rule needs 2-5x fewer boxes on the certificates of a
    region's edge (docs/map.md)."""

    def __init__(self, ev: Evaluator, boxes, budget: ProofBudget, min_width: float, on_proven=None,
                 split: str = "widest"):
        self.ev, self.budget, self.min_width, self.on_proven = ev, budget, min_width, on_proven
        self.rule = check_split(split)
        n = boxes[0].shape[0]
        self.stack = [(*boxes, np.arange(n))]
        self.tree = SplitTree(n)
        self.v_min, self.w_max, self.n_boxes = math.inf, -math.inf, 0
        self.t0 = time.perf_counter()

    def pop(self):
        lo, hi, sg, ids = self.stack.pop()
        if lo.shape[0] > PROOF_BATCH:
            b = PROOF_BATCH
            self.stack.append((lo[b:], hi[b:], sg[b:], ids[b:]))
            lo, hi, sg, ids = lo[:b], hi[:b], sg[:b], ids[:b]
        return lo, hi, sg, ids

    def bound(self, lo, hi, sg, ids):
        """Bound a batch; returns the undecided boxes (with their node ids), their bounds and the
        smear measure of each (None under the widest-side rule)."""
        smear = np.zeros((lo.shape[0], 3)) if self.rule == "smear" else None
        vlo, wup = self.ev.bounds(lo, hi, sg) if smear is None else self.ev.bounds(lo, hi, sg, smear=smear)
        self.n_boxes += lo.shape[0]
        ok = (vlo > 0) & (wup < 0)
        if ok.any():
            self.v_min = min(self.v_min, float(vlo[ok].min()))
            self.w_max = max(self.w_max, float(wup[ok].max()))
            if self.on_proven is not None:
                self.on_proven(lo[ok], hi[ok], sg[ok], vlo[ok], wup[ok])
        bad = np.nonzero(~ok)[0]
        return lo[bad], hi[bad], sg[bad], ids[bad], vlo[bad], wup[bad], None if smear is None else smear[bad]

    def over_budget(self, pending: int) -> Optional[str]:
        """Why the proof stops here (budget spent), or None."""
        if self.n_boxes >= self.budget.max_boxes:
            return (f"budget exhausted ({self.n_boxes} boxes of {self.budget.max_boxes}, {pending} boxes "
                    f"undecided); not proven")
        limit = self.budget.time_limit
        if limit is not None and time.perf_counter() - self.t0 > limit:
            return (f"wall-time safety net of {limit:g} s reached ({self.n_boxes} boxes, {pending} boxes "
                    f"undecided); not proven; this stop depends on the machine's speed and load (the box "
                    f"budget alone is deterministic)")
        return None

    def split(self, lo, hi, sg, ids, smear=None):
        width = hi - lo
        j = np.argmax(width, axis=1)
        rows = np.arange(lo.shape[0])
        if smear is not None:
            measure = np.where(width >= self.min_width, np.nan_to_num(smear, nan=np.inf), 0.0)
            best = np.argmax(measure, axis=1)
            j = np.where(measure[rows, best] > 0, best, j)
        cut = lo[rows, j] + 0.5 * width[rows, j]
        hi_a = hi.copy()
        hi_a[rows, j] = cut
        lo_b = lo.copy()
        lo_b[rows, j] = cut
        children = self.tree.split(ids, j)
        self.stack.append((np.concatenate([lo, lo_b]), np.concatenate([hi_a, hi]), np.concatenate([sg, sg]),
                           children))


def counterexample(ev: Evaluator, d, lo, hi, sg):
    """A box centre that rigorously violates V > 0 or worst V-dot < 0: (reason, box) or None."""
    mid = np.clip(lo + 0.5 * (hi - lo), lo, hi)
    vhi_c, wlo_c = ev.point_values(mid, sg)
    viol = np.nonzero((vhi_c <= 0) | (wlo_c >= 0))[0]
    if not viol.size:
        return None
    i = viol[np.argmax(wlo_c[viol])]
    e = [b[0] for b in to_e_box(mid[i], mid[i], sg[i])]
    what = "V <= 0" if vhi_c[i] <= 0 else f"worst-case V-dot >= {wlo_c[i]:.6g}"
    pt = ", ".join(f"{n} = {x:.6g}" for n, x in zip(d.coords, e))
    return (f"candidate fails: {what} at {pt} on the cube (rigorous point evaluation; "
            f"a property of these coefficients, not a verdict on the gains)", to_e_box(lo[i], hi[i], sg[i]))


def _proven_reason(d, delta, even, sec, n_boxes, v_min, w_max) -> str:
    sing = (f"; {d.n_cancelled} singular monomial(s) |e1|^(-1/3)... cancelled exactly" if d.n_cancelled else "")
    box = "the homogeneous section box with x half-widths " + ", ".join(f"{v:.6g}" for v in sec)
    faces = (f"the faces x_k = +a_k of {box} (the faces x_k = -a_k follow from the "
             "symmetry V(-e) = V(e), f(-e) = -f(e))" if even else f"the six faces of {box}")
    return (f"proven by interval branch and bound (float64, outward rounding) on {n_boxes} boxes "
            f"covering {faces}: V >= {v_min:.6g} and worst-case "
            f"V-dot (|df/dt| <= {float(delta):g}) <= {w_max:.6g}; both sign values on the switching "
            f"surface{sing}; V homogeneous of degree {d.degree}")


@dataclass
class SectionOutcome:
    """Result of :func:`search_section`: proven, the bounds reached (over the boxes decided so far
    when not proven), boxes examined, and (when not proven) the reason and a failing box."""

    proven: bool
    v_min: float
    w_max: float
    n_boxes: int
    reason: str = ""
    box: Optional[list] = None
    tree: Optional[list] = None


def search_section(ev, d, even: bool, sec, budget: ProofBudget, on_proven=None,
                   record: bool = False, split: str = "widest") -> SectionOutcome:
    """Branch and bound of ``ev`` (lower(V) > 0 and upper(W) < 0 on every box) over the section
    box ``sec``; ``ev`` has ``bounds`` and ``point_values`` as :class:`Evaluator`, ``d`` the
    coordinates (``d.coords``); ``on_proven(lo, hi, signs, vlo, wup)`` sees every proven box; with
    ``record`` a proven outcome carries the bisection tree (:class:`SplitTree`, one string per initial
    box of :func:`initial_boxes`); ``split``: the rule of :class:`BoxSearch` ("smear" needs ``ev.bounds``
    to take ``smear=``, as :meth:`Evaluator.bounds` does)."""
    run = BoxSearch(ev, initial_boxes(half=even, section_box=sec), budget, budget.min_width * min(sec), on_proven,
                    split)
    while run.stack:
        lo, hi, sg, ids, vlo, wup, smear = run.bound(*run.pop())
        if lo.shape[0] == 0:
            continue
        v_all, w_all = min(run.v_min, float(vlo.min())), max(run.w_max, float(wup.max()))
        bad = counterexample(ev, d, lo, hi, sg)
        if bad is not None:
            return SectionOutcome(False, v_all, w_all, run.n_boxes, *bad)
        wj = (hi - lo)[np.arange(lo.shape[0]), np.argmax(hi - lo, axis=1)]
        if np.any(wj < run.min_width):
            i = int(np.argmin(wj))
            return SectionOutcome(False, v_all, w_all, run.n_boxes,
                                  f"undecided at resolution {run.min_width:g}: bounds not strict on a box of "
                                  f"width {wj[i]:.3g}", to_e_box(lo[i], hi[i], sg[i]))
        spent = run.over_budget(sum(s[0].shape[0] for s in run.stack) + lo.shape[0])
        if spent is not None:
            i = int(np.argmax(wup))
            return SectionOutcome(False, v_all, w_all, run.n_boxes, spent, to_e_box(lo[i], hi[i], sg[i]))
        run.split(lo, hi, sg, ids, smear)
    return SectionOutcome(True, run.v_min, run.w_max, run.n_boxes, tree=run.tree.encode() if record else None)


def prove(controller: str, gains: Mapping, delta: float, terms: Sequence[Term], coeffs: Sequence,
          budget: ProofBudget = ProofBudget(), split: str = PROOF_SPLIT, record: bool = True,
          interval_kernel: str | None = None) -> ProofResult:
    """Prove V > 0 and worst-case V-dot < 0 on the Delta-scaled homogeneous section (:func:`section`).

    controller: "dic" | "3sta"; gains: {"k1","k2","k3"} floats (exact binary values); delta: bound on
    |df/dt| (rad/s^3); terms/coeffs: V = sum coeffs[i] * terms[i], coeffs exact (Fraction or int; floats
    are taken as their exact binary value); budget: :class:`ProofBudget`; split: the rule that picks the
    side a box is halved along (:data:`SPLIT_RULES`, see :class:`BoxSearch`); record: False leaves
    a proven result without its tree (for callers that write no certificate); interval_kernel: a name of
    :data:`.natural_c.INTERVAL_KERNELS` (None: ``defaults.INTERVAL_KERNEL``; every kernel gives the same
    ends bit for bit, so the same result).  Bad input raises InputError.
    """
    t0 = time.perf_counter()
    natural_c.check_kernel(interval_kernel)
    coeffs = validate(controller, gains, delta, terms, coeffs)
    check_split(split)

    def result(proven, v, w, n, reason, box=None):
        margin = min(v, -w) if not (math.isnan(v) or math.isnan(w)) else -math.inf
        return ProofResult(bool(proven), float(v), float(w), float(margin), int(n),
                           time.perf_counter() - t0, reason, box)

    try:
        d = derive(controller, gains, delta, list(terms), coeffs)
    except NotProvable as exc:
        return result(False, math.nan, math.nan, 0, f"not provable: {exc}")
    ev = Evaluator(d, interval_kernel)
    even, sec = is_even(terms, coeffs), section(delta)
    out = search_section(ev, d, even, sec, budget, record=record, split=split)
    if not out.proven:
        return result(False, out.v_min, out.w_max, out.n_boxes, out.reason, out.box)
    res = result(True, out.v_min, out.w_max, out.n_boxes,
                 _proven_reason(d, delta, even, sec, out.n_boxes, out.v_min, out.w_max))
    if record:
        res.tree = {"section": [float(a) for a in sec], "half": bool(even), "roots": out.tree}
    return res

def enclose_boxes(controller, gains, delta, terms, coeffs, x_lo, x_hi):
    """Rigorous enclosures on boxes given in signed x = (sign(e1)|e1|^(1/3), sign(x2)|x2|^(1/2), e3).

    x_lo, x_hi: arrays (N, 3); no box may contain a point with x_j = 0 in its interior
    (each side is on one side of every coordinate plane).  Returns (v_lo, v_hi, w_lo, w_hi):
    bounds of V and of the worst-case V-dot over |df/dt| <= delta, valid for every point of the
    box that is off the coordinate planes (for boxes touching a plane, w_hi covers both sign
    values there; w_lo is then only the bound for the box's side values).  For tests and
    diagnostics; raises ValueError for structurally unprovable candidates.
    """
    coeffs = validate(controller, gains, delta, terms, coeffs)
    try:
        d = derive(controller, gains, delta, list(terms), coeffs)
    except NotProvable as exc:
        raise ValueError(str(exc)) from None
    x_lo = np.asarray(x_lo, float)
    x_hi = np.asarray(x_hi, float)
    if np.any((x_lo < 0) & (x_hi > 0)):
        raise ValueError("a box straddles a coordinate plane")
    signs = np.where(x_hi > 0, 1, -1).astype(np.int64)
    lo = np.where(signs > 0, x_lo, -x_hi)
    hi = np.where(signs > 0, x_hi, -x_lo)
    ev = Evaluator(d)
    vlo, wup = ev.bounds(lo, hi, signs)
    vhi, wlo = ev.side_bounds(lo, hi, signs, "enclose")
    return vlo, vhi, wlo, wup
