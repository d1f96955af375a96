"""Replay of a recorded proof: every leaf box of the certificate's bisection tree, checked exactly.

What is verified for one certificate entry (V = sum c_i T_i, gains, Delta, recorded tree):

1. Coverage.  The checker builds the section itself from the recorded half-widths a (any a > 0 is
   a section of the dilation x -> t x): the faces |x_k| = a_k, each split into the orthants of the
   other two coordinates (all six faces, or only x_k = +a_k when V is even and the checker has
   verified that V-dot is symmetric, see 4).  Each root's string is decoded in pre-order (``0``,
   ``1``, ``2``: halve along that coordinate at the exact midpoint; ``L``: leaf), so the leaves
   partition the root by construction; a string that ends early or has characters left over is
   rejected.
2. On every leaf (closed box in x >= 0 with the root's orthant sigma): V >= lower bound > 0, and
   V-dot < 0 for d = +-Delta and the switching sign s = sigma_sw, or both s = +-1 when the box
   touches the switching plane (the Filippov set: V-dot is affine in s and in d).
3. On every face of a leaf that lies on coordinate planes: V-dot of each adjacent orthant (the
   limit of the gradient from the other side) < 0, with s as in 2.
4. For the half section: V(-z) = V(z) and V-dot(-z; -s, -d) = V-dot(z; s, d) exactly, orthant by
   orthant, so the faces x_k = -a_k carry the same values.

5. Homogeneity, the premise of the section argument: V has one degree m > 0 in x and every V-dot
   (d = +-Delta fixed, d has weight 0) the degree m - 1, checked on the derived polynomials.

The polynomials come from :mod:`.derivation` (SymPy), the bounds from :mod:`.boxes` (exact
integers on dyadic boxes).  Nothing here imports the prover.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product
from typing import Optional

from .boxes import ExactPoly, NotHomogeneous, dyadic
from .derivation import NotCheckable, all_orthants, orthant_polys, restrict
from .laws import SWITCHING

#: deepest bisection a recorded tree may have (the prover stops at relative width 1e-9, ~3 * 30)
MAX_DEPTH = 400


@dataclass
class Replay:
    """Outcome of :func:`replay`: ok, leaves checked, exact bounds reached, and the problem (None: ok)."""

    ok: bool
    n_leaves: int = 0
    v_min: Optional[Fraction] = None
    vdot_max: Optional[Fraction] = None
    problem: Optional[str] = None
    notes: list = field(default_factory=list)


class _Orthants:
    """V and the restricted V-dot polynomials of each orthant, derived on first use."""

    def __init__(self, controller, gains, terms, coeffs, names, delta):
        self.args = (controller, gains, terms, coeffs)
        self.names, self.delta = names, Fraction(delta)
        self.raw, self.V, self.W = {}, {}, {}

    def polys(self, sigma):
        if sigma not in self.raw:
            self.raw[sigma] = orthant_polys(*self.args, sigma, self.names)
            self.V[sigma] = ExactPoly(self.raw[sigma][0])
            if self.V[sigma].degree <= 0:
                raise NotCheckable(f"V has degree {self.V[sigma].degree} in the orthant {sigma}, not > 0")
        return self.raw[sigma]

    def v(self, sigma) -> ExactPoly:
        self.polys(sigma)
        return self.V[sigma]

    def w(self, sigma, s, d_sign) -> ExactPoly:
        key = (sigma, s, d_sign)
        if key not in self.W:
            w = ExactPoly(restrict(self.polys(sigma)[1], s, d_sign * self.delta))
            m = self.V[sigma].degree
            if w.items and w.degree != m - 1:
                raise NotCheckable(f"V-dot has degree {w.degree} in the orthant {sigma}, not deg V - 1 = {m - 1}: "
                                   f"the section argument needs homogeneity")
            self.W[key] = w
        return self.W[key]


def roots(section, half: bool) -> list:
    """(lo, hi, E, sigma) of the initial boxes [lo, hi] / 2^E (integers), in the order of the recorded
    strings: faces k = 0, 1, 2, side signs in the order (+,+,+), (+,+,-), ... (skipping sigma_k < 0
    when ``half``)."""
    a, e = dyadic(section)
    out = []
    for k in range(3):
        for sigma in product((1, -1), repeat=3):
            if half and sigma[k] < 0:
                continue
            lo = [0, 0, 0]
            lo[k] = a[k]
            out.append((lo, list(a), e, sigma))
    return out


def leaves(code: str, lo, hi, e: int):
    """Yield the leaf boxes (lo, hi, E) of one root's pre-order string (a halving doubles the integers
    and cuts at Lo + Hi, exactly the midpoint); ValueError when malformed."""
    todo = [(list(lo), list(hi), e, 0)]
    i = 0
    while todo:
        if i >= len(code):
            raise ValueError("the string ends before the tree is complete")
        c = code[i]
        i += 1
        blo, bhi, be, depth = todo.pop()
        if c == "L":
            yield blo, bhi, be
            continue
        if c not in "012" or depth >= MAX_DEPTH:
            raise ValueError(f"unexpected {c!r} at position {i}" if c not in "012"
                             else f"deeper than {MAX_DEPTH} halvings")
        j = int(c)
        lo2, hi2 = [2 * v for v in blo], [2 * v for v in bhi]
        cut = blo[j] + bhi[j]
        up_lo, low_hi = list(lo2), list(hi2)
        up_lo[j], low_hi[j] = cut, cut
        todo.append((up_lo, hi2, be + 1, depth + 1))
        todo.append((lo2, low_hi, be + 1, depth + 1))
    if i != len(code):
        raise ValueError(f"{len(code) - i} character(s) after the end of the tree")


def _symmetric(orth: _Orthants) -> Optional[str]:
    for sigma in all_orthants():
        V, W = orth.polys(sigma)
        mV, mW = orth.polys(tuple(-v for v in sigma))
        if V != mV:
            return f"V(-z) != V(z) in the orthant {sigma}"
        flipped = {(*k[:3], k[3], k[4]): c * (-1) ** (k[3] + k[4]) for k, c in mW.items()}
        if flipped != W:
            return f"V-dot(-z; -s, -d) != V-dot(z; s, d) in the orthant {sigma}"
    return None


def _less(a, b) -> bool:
    """a < b for exact pairs (numerator, denominator > 0)."""
    return a[0] * b[1] < b[0] * a[1]


class _Bounds:
    def __init__(self):
        self.v_min, self.w_max, self.n = None, None, 0

    def add(self, v, w):
        if self.v_min is None or _less(v, self.v_min):
            self.v_min = v
        if self.w_max is None or _less(self.w_max, w):
            self.w_max = w

    def exact(self):
        return tuple(None if b is None else Fraction(*b) for b in (self.v_min, self.w_max))


def _check_leaf(orth, sw, sigma, lo, hi, e, acc) -> Optional[str]:
    v = orth.v(sigma).lower(lo, hi, e)
    if v[0] <= 0:
        return "V > 0 not shown"
    touch = [lo[j] == 0 for j in range(3)]
    signs = (1, -1) if touch[sw] else (sigma[sw],)
    worst = None
    for s in signs:
        for pm in (1, -1):
            u = orth.w(sigma, s, pm).upper(lo, hi, e)
            if u[0] >= 0:
                return f"V-dot < 0 not shown (s = {s:+d}, d = {pm:+d} Delta)"
            worst = u if worst is None or _less(worst, u) else worst
    planes = [j for j in range(3) if touch[j]]
    for flips in product((False, True), repeat=len(planes)):
        if not any(flips):
            continue
        other = list(sigma)
        flo, fhi = list(lo), list(hi)
        for j, f in zip(planes, flips):
            if f:
                other[j] = -other[j]
                fhi[j] = lo[j]
        for s in signs:
            for pm in (1, -1):
                u = orth.w(tuple(other), s, pm).upper(flo, fhi, e)
                if u[0] >= 0:
                    return f"V-dot < 0 not shown on the face towards the orthant {tuple(other)}"
                worst = u if _less(worst, u) else worst
    acc.add(v, worst)
    return None


def recorded_leaves(record) -> int:
    """The number of leaf boxes a recorded tree ({"roots": [pre-order strings]}, or None) names: its
    ``L`` characters (what :func:`replay` checks when every box passes and the strings are well formed)."""
    return 0 if record is None else sum(code.count("L") for code in record["roots"])


def replay(controller, gains, delta, terms, coeffs, names, record, progress=None) -> Replay:
    """Check one entry against its recorded tree ``record`` ({"section", "half", "roots"}, or None).

    terms: (powers (3 exact), kinds (3 of "abs"/"sgn")); coeffs: exact rationals; names: the three
    coordinate names.  ``progress``: optional ``progress(done, total)``, called with 0 before the
    work and after every leaf box checked (total: :func:`recorded_leaves`); the replay never prints.
    Returns a :class:`Replay`; never raises for a bad tree (it is a problem)."""
    if record is None:
        return Replay(False, problem="the certificate records no proof (no bisection tree) to check")
    total = recorded_leaves(record)
    if progress is not None:
        progress(0, total)
    orth = _Orthants(controller, gains, terms, coeffs, names, delta)
    sw = SWITCHING[controller]
    try:
        if record["half"]:
            asym = _symmetric(orth)
            if asym is not None:
                return Replay(False, problem=f"the tree covers only the faces x_k = +a_k, but {asym}")
        boxes = roots(record["section"], record["half"])
        if len(boxes) != len(record["roots"]):
            return Replay(False, problem=f"{len(record['roots'])} recorded trees for {len(boxes)} initial boxes")
        acc = _Bounds()
        for r, ((lo, hi, e, sigma), code) in enumerate(zip(boxes, record["roots"])):
            try:
                for blo, bhi, be in leaves(code, lo, hi, e):
                    acc.n += 1
                    bad = _check_leaf(orth, sw, sigma, blo, bhi, be, acc)
                    if progress is not None:
                        progress(acc.n, total)
                    if bad is not None:
                        box = ", ".join(f"x{j + 1} in [{a / 2 ** be:.6g}, {b / 2 ** be:.6g}]" for j, (a, b) in
                                        enumerate(zip(blo, bhi)))
                        return Replay(False, acc.n, *acc.exact(),
                                      f"{bad} on a recorded box (root {r + 1}, orthant {sigma}: {box})")
            except ValueError as exc:
                return Replay(False, acc.n, *acc.exact(), f"recorded tree {r + 1} is malformed: {exc}")
    except (NotCheckable, NotHomogeneous) as exc:
        return Replay(False, problem=f"not checkable: {exc}")
    return Replay(True, acc.n, *acc.exact())
