"""Terms of homogeneous Lyapunov candidates ("generalized forms").

A candidate is V = sum_i w_i * T_i with monomial terms

    T = [x1]^p1 * [x2]^p2 * [x3]^p3,

where ``[x]^p`` is ``|x|^p`` (kind ``"abs"``) or ``sign(x)|x|^p`` (kind ``"sgn"``), the
powers are exact rationals, and the coordinates are

* DIC:   (x1, x2, x3) = (e1, e2, e3)   -- the error system (23);
* 3-STA: (x1, x2, x3) = (e1, psi, e3)  -- psi = e2 + k2 sign(e1)|e1|^(2/3), eq. (11).

Both systems are homogeneous with weights r = (3, 2, 1) (psi has weight 2), so a term
has homogeneous degree ``3 p1 + 2 p2 + p3``.

This module only *describes* terms (data, with a JSON form used by certificate
files).  The search (``exo_verify.lyapunov``) and the independent interval proof each
derive V-dot from these descriptions on their own code paths.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

from ..errors import InputError

KINDS = ("abs", "sgn")
WEIGHTS = (3, 2, 1)
COORDINATES = {"dic": ("e1", "e2", "e3"), "3sta": ("e1", "psi", "e3")}


@dataclass(frozen=True)
class Term:
    """One monomial ``prod_j [x_j]^{powers[j]}`` with ``kinds[j]`` in {"abs", "sgn"}."""

    powers: tuple  # 3 Fractions, >= 0
    kinds: tuple   # 3 strings from KINDS

    def __post_init__(self):
        if len(self.powers) != 3 or len(self.kinds) != 3:
            raise ValueError("a term has exactly three factors")
        object.__setattr__(self, "powers", tuple(Fraction(p) for p in self.powers))
        for p, k in zip(self.powers, self.kinds):
            if p < 0:
                raise ValueError(f"negative power {p} in a Lyapunov term")
            if k not in KINDS:
                raise ValueError(f"unknown factor kind {k!r}")

    @property
    def degree(self) -> Fraction:
        """Homogeneous degree with weights (3, 2, 1)."""
        return sum(w * p for w, p in zip(WEIGHTS, self.powers))

    def label(self, coords: Sequence[str] = ("x1", "x2", "x3")) -> str:
        """Readable form, e.g. ``|e1|^(4/3)`` or ``sgn(e1)|e1|^(2/3)*psi``."""
        parts = []
        for name, p, k in zip(coords, self.powers, self.kinds):
            if p == 0 and k == "abs":
                continue
            if p == 0:
                parts.append(f"sgn({name})")
            elif p == 1 and k == "sgn":
                parts.append(name)
            else:
                base = f"|{name}|" if k == "abs" else f"sgn({name})|{name}|"
                parts.append(base if p == 1 else f"{base}^({p})")
        return "*".join(parts) or "1"

    def to_json(self, coords: Sequence[str]) -> dict:
        return {name: [str(p), k] for name, p, k in zip(coords, self.powers, self.kinds)}

    @staticmethod
    def from_json(obj, coords: Sequence[str], where: str = "term") -> "Term":
        if not isinstance(obj, dict) or set(obj) != set(coords):
            raise InputError(f"{where}: expected keys {', '.join(coords)}")
        powers, kinds = [], []
        for name in coords:
            item = obj[name]
            if not (isinstance(item, list) and len(item) == 2 and isinstance(item[0], str)):
                raise InputError(f"{where}.{name}: expected [\"power\", \"abs\"|\"sgn\"]")
            try:
                p = Fraction(item[0])
            except (ValueError, ZeroDivisionError):
                raise InputError(f"{where}.{name}: power {item[0]!r} is not a rational number") from None
            if p < 0 or item[1] not in KINDS:
                raise InputError(f"{where}.{name}: power must be >= 0 and kind 'abs' or 'sgn'")
            powers.append(p)
            kinds.append(item[1])
        return Term(tuple(powers), tuple(kinds))
