"""Reader of ITL files: the portable format of the ITF1788 interval test vectors (IEEE 1788-2015).

A file is a sequence of ``testcase NAME { op ARGS = RESULTS [signal NAME ...]; ... }`` blocks with
``/* */`` and ``//`` comments.  A value is an interval ``[lo, hi]`` (``[x]`` is a point,
``[empty]``, ``[entire]``, ``[nai]``), optionally decorated (``_com``, ``_dac``, ``_def``,
``_trv``, ``_ill``), a number (decimal ``-0.1``, ``1e-3`` or hexadecimal ``0X1.8P+1``), a string
or a name (``true``).

Numbers are read exactly (:class:`fractions.Fraction`).  Following the ITF1788 convention an
interval literal denotes the tightest float64 interval that contains it: its lower end is rounded
down and its upper end up (:func:`float_down`, :func:`float_up`), so ``[0.1,0.1]`` is the two-float
hull of 1/10.  A malformed file raises :class:`exo_verify.errors.InputError` naming the file and line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from ..errors import InputError

DECORATIONS = ("com", "dac", "def", "trv", "ill")
MAX_FLOAT = 1.7976931348623157e308

_TOKEN = re.compile(r"""
    (?P<space>\s+)
  | (?P<block>/\*)
  | (?P<line>//[^\n]*)
  | (?P<interval>\[[^\[\]]*\](?:_[A-Za-z]+)?)
  | (?P<string>"[^"\n]*")
  | (?P<number>[-+]?(?:0[xX][0-9A-Fa-f.]+(?:[pP][-+]?\d+)?|(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?))
  | (?P<name>[-+]?[A-Za-z_][A-Za-z0-9_.]*)
  | (?P<punct>[{}=;])
""", re.VERBOSE)
_HEX = re.compile(r"([-+]?)0[xX]([0-9A-Fa-f]*)(?:\.([0-9A-Fa-f]*))?(?:[pP]([-+]?\d+))?")
_DEC = re.compile(r"([-+]?)(\d*)(?:\.(\d*))?(?:[eE]([-+]?\d+))?")
_INFINITE = {"infinity", "inf", "+infinity", "+inf", "-infinity", "-inf"}


def float_down(c: Fraction) -> float:
    """The largest float64 <= the exact rational ``c`` (-inf below -MAX_FLOAT)."""
    try:
        f = float(c)  # correctly rounded to nearest (CPython's int / int)
    except OverflowError:
        return MAX_FLOAT if c > 0 else -math.inf
    if Fraction(f) > c:
        f = math.nextafter(f, -math.inf)
    return f


def float_up(c: Fraction) -> float:
    """The smallest float64 >= the exact rational ``c`` (+inf above MAX_FLOAT)."""
    return -float_down(-c)


def parse_number(text: str) -> Fraction:
    """The exact rational of a decimal or hexadecimal (``0X1.8P+1``) literal; ValueError if malformed."""
    m = _HEX.fullmatch(text)
    if m:
        sign, whole, frac, exp = m.groups()
        frac = frac or ""
        if not (whole or frac):
            raise ValueError(f"malformed number '{text}'")
        value = Fraction(int(whole + frac, 16)) * Fraction(2) ** (int(exp or 0) - 4 * len(frac))
        return -value if sign == "-" else value
    m = _DEC.fullmatch(text)
    if not m or not (m.group(2) or m.group(3)):
        raise ValueError(f"malformed number '{text}'")
    sign, whole, frac, exp = m.groups()
    frac = frac or ""
    value = Fraction(int((whole or "0") + frac)) * Fraction(10) ** (int(exp or 0) - len(frac))
    return -value if sign == "-" else value


@dataclass(frozen=True)
class Value:
    """One argument or result of a vector.

    ``kind`` is ``"interval"``, ``"number"``, ``"string"`` or ``"name"``.  For an interval, ``lo``
    and ``hi`` are the exact ends (Fraction, or the floats -inf / +inf), None when ``empty`` or
    ``nai``; ``lo_neg_zero`` / ``hi_neg_zero`` record an end written ``-0``; ``decoration`` is the
    suffix (None when undecorated).  For a number, ``lo == hi`` is its exact value.
    """

    kind: str
    text: str
    lo: object = None
    hi: object = None
    empty: bool = False
    nai: bool = False
    decoration: str | None = None
    lo_neg_zero: bool = False
    hi_neg_zero: bool = False

    @property
    def bounded(self) -> bool:
        """True for a non-empty interval with two finite ends."""
        return self.kind == "interval" and not (self.empty or self.nai) \
            and isinstance(self.lo, Fraction) and isinstance(self.hi, Fraction)

    def floats(self) -> tuple[float, float]:
        """The tightest float64 interval ``(lo, hi)`` containing this (non-empty) interval literal:
        lo rounded down, hi rounded up, an end written ``-0`` kept as -0.0."""
        lo = self.lo if isinstance(self.lo, float) else float_down(self.lo)
        hi = self.hi if isinstance(self.hi, float) else float_up(self.hi)
        return (-0.0 if self.lo_neg_zero and lo == 0 else lo), (-0.0 if self.hi_neg_zero and hi == 0 else hi)


@dataclass(frozen=True)
class Vector:
    """One test vector ``op ARGS = RESULTS;`` with where it was read (``file``, 1-based ``line``)."""

    op: str
    args: tuple
    results: tuple
    signals: tuple
    testcase: str
    file: str
    line: int
    text: str

    @property
    def decorated(self) -> bool:
        """True when an argument or result is decorated or NaI (IEEE 1788 decorated arithmetic)."""
        return any(v.kind == "interval" and (v.decoration is not None or v.nai) for v in self.args + self.results)

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"


def _end(text: str, name: str, line: int) -> tuple[object, bool]:
    t = text.strip()
    if t.lower() in _INFINITE:
        return (-math.inf if t.startswith("-") else math.inf), False
    try:
        value = parse_number(t)
    except ValueError:
        raise InputError(f"{name}:{line}: malformed interval end '{t}'") from None
    return value, value == 0 and t.startswith("-")


def parse_interval(token: str, name: str = "<itl>", line: int = 1) -> Value:
    """A :class:`Value` of kind ``"interval"`` from a token such as ``[1.0,0X2P+0]_com``;
    InputError (naming ``name`` and ``line``) when malformed or lo > hi."""
    body, _, dec = token[1:].partition("]")
    dec = dec[1:] if dec else None
    if dec is not None and dec not in DECORATIONS:
        raise InputError(f"{name}:{line}: unknown decoration '_{dec}' in {token}")
    inner = body.strip().lower()
    if inner in ("", "empty"):
        return Value("interval", token, empty=True, decoration=dec)
    if inner == "entire":
        return Value("interval", token, -math.inf, math.inf, decoration=dec)
    if inner == "nai":
        if dec is not None:
            raise InputError(f"{name}:{line}: NaI cannot be decorated: {token}")
        return Value("interval", token, nai=True)
    parts = body.split(",")
    if len(parts) > 2:
        raise InputError(f"{name}:{line}: an interval has at most two ends: {token}")
    lo, lo_nz = _end(parts[0], name, line)
    hi, hi_nz = _end(parts[-1], name, line)
    if lo > hi or lo == math.inf or hi == -math.inf:
        raise InputError(f"{name}:{line}: not an interval (lo > hi or an infinite end on the wrong side): {token}")
    return Value("interval", token, lo, hi, decoration=dec, lo_neg_zero=lo_nz, hi_neg_zero=hi_nz)


def _tokens(text: str, name: str):
    pos, line = 0, 1
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            what = "'[' without its ']'" if text[pos] == "[" else f"unexpected character {text[pos]!r}"
            raise InputError(f"{name}:{line}: {what}")
        kind, tok = m.lastgroup, m.group()
        if kind == "block":
            end = text.find("*/", pos + 2)
            if end < 0:
                raise InputError(f"{name}:{line}: comment '/*' is never closed")
            tok = text[pos:end + 2]
        elif kind not in ("space", "line"):
            yield kind, tok, line, pos
        line += tok.count("\n")
        pos += len(tok)


def _value(kind: str, tok: str, name: str, line: int) -> Value:
    if kind == "interval":
        return parse_interval(tok, name, line)
    if kind == "number":
        try:
            v = parse_number(tok)
        except ValueError:
            raise InputError(f"{name}:{line}: malformed number '{tok}'") from None
        return Value("number", tok, v, v)
    if kind == "string":
        return Value("string", tok)
    if tok.lower() in _INFINITE:
        v = -math.inf if tok.startswith("-") else math.inf
        return Value("number", tok, v, v)
    return Value("name", tok)


def parse_itl(text: str, name: str = "<itl>") -> list[Vector]:
    """Every vector of an ITL file's ``text`` in file order; ``name`` is used in messages.

    Raises InputError ``"NAME:LINE: what is wrong"`` on any syntax error."""
    vectors, toks = [], list(_tokens(text, name))
    i = 0

    def need(cond, line, what):
        if not cond:
            raise InputError(f"{name}:{line}: {what}")

    while i < len(toks):
        kind, tok, line, _ = toks[i]
        need(kind == "name" and tok == "testcase", line, f"expected 'testcase', found '{tok}'")
        need(i + 2 < len(toks) and toks[i + 1][0] == "name" and toks[i + 2][1] == "{", line,
             "expected 'testcase NAME {'")
        case, i = toks[i + 1][1], i + 3
        while True:
            need(i < len(toks), line, f"testcase {case}: '}}' missing at the end of the file")
            kind, tok, line, start = toks[i]
            if tok == "}":
                i += 1
                break
            need(kind == "name", line, f"expected an operation name, found '{tok}'")
            i += 1
            sides, signals, side = ([], []), [], 0
            while True:
                need(i < len(toks), line, f"'{tok} ...': ';' missing at the end of the file")
                k, t, ln, pos = toks[i]
                i += 1
                if t == ";":
                    break
                need(t not in "{}", line, f"'{tok} ...': ';' missing (found '{t}' on line {ln})")
                if t == "=":
                    need(side == 0, ln, f"'{tok} ...': a second '='")
                    side = 1
                elif k == "name" and t == "signal":
                    need(side == 1 and i < len(toks) and toks[i][0] == "name", ln,
                         f"'{tok} ...': 'signal' must follow the result and name a signal")
                    signals.append(toks[i][1])
                    i += 1
                else:
                    need(not signals, ln, f"'{tok} ...': a value after 'signal'")
                    sides[side].append(_value(k, t, name, ln))
            need(side == 1, line, f"'{tok} ...': no '=' before ';'")
            source = " ".join(text[start:pos + 1].split())
            vectors.append(Vector(tok, tuple(sides[0]), tuple(sides[1]), tuple(signals), case, name, line, source))
    return vectors


def read_itl(path) -> list[Vector]:
    """The vectors of the ITL file at ``path`` (named by its file name in messages);
    InputError when it cannot be read or does not parse."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise InputError(f"{path}: cannot read the ITL file ({reason})") from None
    return parse_itl(text, str(path))
