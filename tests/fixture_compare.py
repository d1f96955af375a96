"""Comparison of results with stored fixtures: exact where a quantity is exact, within a stated
tolerance where it is a float.

This is the one place where a test compares its output with a file of ``tests/fixtures/regression``
(``tests/test_fixture_compare.py`` checks that no test reads those files otherwise, and that a
loaded fixture cannot be compared with ``==``).  A fixture test must not pass or fail with a
patch release of numpy, SciPy, CasADi or an LP solver, so every number is compared by its kind.

Kinds of quantity and their tolerances (two numbers match when
``|a - b| <= rel * max(|a|, |b|) + floor``):

========== ============ ======================================================================
kind       tolerance    what it covers
========== ============ ======================================================================
exact      0            strings (outside the numbers in them), booleans, None, integers that
                        are functions of exact inputs (joints, exit statuses, counts of terms,
                        of verdicts, of replayed boxes of a recorded tree), dictionary keys,
                        list lengths
computed   rel 1e-9     floats computed from exact inputs by closed forms (gains, Delta, the
                        map's logarithmic grids, the paper's conditions): only the last bits of
                        libm or numpy may differ
solver     rel 1e-6     floats that depend on an LP solution (margins, the exact binary
                        coefficients of V and everything evaluated from them: sampled extrema
                        of V and V-dot, interval bounds, bracket ends); in a list (a coefficient
                        vector, a sample point) the floor is ``rel`` times the list's largest
                        magnitude, since an LP solution is accurate relative to its norm
work       rel 0.1      integers counting work done downstream of an LP solution (LP rounds,
                        working points, boxes of a proof, searches of a bracket, block jobs),
                        and the number of leaves of a recorded proof tree, whose shape is
                        compared only through that count
printed    1 unit       numbers inside printed text: integers exactly, floats within one unit
           + rel 1e-6   of their last printed digit plus the solver tolerance (a printed
                        figure may round the other way); integers that a pattern marks as
                        work (``"18500 boxes"``) with the work tolerance
========== ============ ======================================================================

Runs of spaces in printed text are compared as one space (a column may widen by a digit);
lines and every other character compare exactly.  Wall-clock figures (``seconds`` fields, "1.3 s"
in text) and the examples folder are normalised before any comparison.
"""

from __future__ import annotations

import json
import math
import re
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
FIXTURES = ROOT / "tests" / "fixtures" / "regression"

#: relative tolerance (and floor) per kind of quantity; see the module docstring
TOLERANCE = {"exact": 0.0, "computed": 1e-9, "solver": 1e-6, "work": 0.1}
FLOOR = 1e-300

#: keys whose numbers are of the solver kind (floats) or the work kind (integers)
SOLVER_KEYS = frozenset({"lp_margin", "min_V", "max_worst_Vdot", "worst_point_x", "margin", "v_min", "vdot_max",
                         "coefficients", "proven", "refuted", "ratio"})
WORK_KEYS = frozenset({"rounds", "working_points", "n_boxes", "searches", "proofs", "points_proven_by_blocks",
                       "block_proof_jobs", "blocks_proven_by_a_common_certificate", "points_run_one_by_one",
                       "of_which_proven_by_a_neighbours_certificate"})
#: keys holding a recorded proof tree (compared by its number of leaves, work kind)
TREE_KEYS = frozenset({"tree"})
#: printed integers of the work kind: the count before "boxes" in a line that is not a replay
WORK_IN_TEXT = re.compile(r"(?<!replay of )\b(\d+) boxes\b")

_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
_TIME = re.compile(r"\d+(\.\d+)? s\b")
_SPACES = re.compile(r" +")


class Expected:
    """A loaded fixture: compared only by :func:`assert_matches`, never by ``==``."""

    __slots__ = ("value", "name")

    def __init__(self, value, name: str):
        self.value, self.name = value, name

    def __eq__(self, other):
        raise TypeError(f"fixture {self.name}: compare it with fixture_compare.assert_matches, not ==")

    __hash__ = None


def _drop_seconds(obj):
    if isinstance(obj, dict):
        return {k: (None if k == "seconds" else _drop_seconds(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_drop_seconds(v) for v in obj]
    return obj


def normalise_text(text: str) -> str:
    """Wall-clock figures replaced by ``<t> s``."""
    return _TIME.sub("<t> s", text)


def fixture_path(name: str) -> Path:
    return FIXTURES / name


def load_json(name: str) -> Expected:
    """A JSON fixture, with ``{EXAMPLES}`` resolved and ``seconds`` fields dropped."""
    text = fixture_path(name).read_text().replace("{EXAMPLES}", str(EXAMPLES))
    return Expected(_drop_seconds(json.loads(text)), name)


def load_text(name: str) -> Expected:
    """A text fixture, with ``{EXAMPLES}`` resolved and wall-clock figures normalised."""
    return Expected(normalise_text(fixture_path(name).read_text().replace("{EXAMPLES}", str(EXAMPLES))), name)


def load_output(name: str) -> tuple[Expected, int]:
    """A fixture of printed lines whose last line is the exit status: (the lines, the status)."""
    lines = load_text(name).value.splitlines()
    return Expected("\n".join(lines[:-1]) + "\n", name), int(lines[-1])


def actual_json(obj):
    """A result prepared like a JSON fixture: ``seconds`` fields dropped."""
    return _drop_seconds(obj)


def close(a: float, b: float, rel: float, floor: float = 0.0) -> bool:
    """``|a - b| <= rel * max(|a|, |b|) + floor``; NaN matches only NaN, infinities only themselves."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b)) + floor


def _fail(path: str, what: str):
    raise AssertionError(f"{path or '<root>'}: {what}")


def _as_number(x):
    """A float, or None: floats and rational strings ("a/b", as the certificates record them)."""
    if isinstance(x, bool) or x is None:
        return None
    if isinstance(x, (int, float)):
        return float(x)
    if isinstance(x, str) and re.fullmatch(r"-?\d+(/\d+)?", x.strip()):
        return float(Fraction(x.strip()))
    return None


def _leaves(tree) -> int:
    return str(tree.get("roots", "")).count("L") if isinstance(tree, dict) else str(tree).count("L")


def _compare_number(a, e, kind: str, path: str, floor: float = 0.0):
    if isinstance(e, bool) or isinstance(a, bool):
        if a is not e:
            _fail(path, f"{a!r} != {e!r}")
        return
    if isinstance(e, int) and isinstance(a, int) and kind not in ("work", "solver"):
        if a != e:
            _fail(path, f"{a} != {e} (exact)")
        return
    rel = TOLERANCE[kind]
    if not close(float(a), float(e), rel, floor):
        _fail(path, f"{a!r} != {e!r} ({kind} kind, rel {rel:g})")


def _kind_of(key: str, inherited: str) -> str:
    if key in SOLVER_KEYS:
        return "solver"
    if key in WORK_KEYS:
        return "work"
    return inherited


def _compare(a, e, path: str, kind: str):
    if isinstance(e, dict):
        if not isinstance(a, dict):
            _fail(path, f"expected a mapping, got {type(a).__name__}")
        if set(a) != set(e):
            _fail(path, f"keys differ: missing {sorted(set(e) - set(a))}, extra {sorted(set(a) - set(e))}")
        for key in e:
            sub = f"{path}.{key}" if path else str(key)
            if key in TREE_KEYS and e[key] is not None:
                _compare_tree(a[key], e[key], sub)
            else:
                _compare(a[key], e[key], sub, _kind_of(key, kind))
        return
    if isinstance(e, list):
        if not isinstance(a, list) or len(a) != len(e):
            _fail(path, f"expected a list of {len(e)}, got {a!r:.80}")
        nums = [_as_number(x) for x in e]
        floor = 0.0
        if kind == "solver" and e and all(n is not None for n in nums):
            floor = TOLERANCE["solver"] * max(abs(n) for n in nums)
            for i, (x, y) in enumerate(zip(a, e)):
                if _as_number(x) is None:
                    _fail(f"{path}[{i}]", f"expected a number, got {x!r}")
                _compare_number(_as_number(x), _as_number(y), kind, f"{path}[{i}]", floor)
            return
        for i, (x, y) in enumerate(zip(a, e)):
            _compare(x, y, f"{path}[{i}]", kind)
        return
    if isinstance(e, str):
        if kind == "solver" and _as_number(e) is not None and _as_number(a) is not None:
            _compare_number(_as_number(a), _as_number(e), kind, path)
        elif not isinstance(a, str):
            _fail(path, f"expected text, got {a!r}")
        else:
            _compare_text(a, e, path)
        return
    if e is None or isinstance(e, bool):
        if a is not e:
            _fail(path, f"{a!r} != {e!r}")
        return
    if isinstance(e, (int, float)):
        if isinstance(a, bool) or not isinstance(a, (int, float)):
            _fail(path, f"expected a number, got {a!r}")
        _compare_number(a, e, "computed" if kind == "exact" and isinstance(e, float) else kind, path)
        return
    _fail(path, f"unsupported fixture value {e!r}")


def _compare_tree(a, e, path: str):
    if not isinstance(a, dict) or set(a) != set(e):
        _fail(path, "proof tree record differs in its fields")
    for key in e:
        if key != "roots":
            _compare(a[key], e[key], f"{path}.{key}", "exact")
    _compare_number(_leaves(a), _leaves(e), "work", f"{path} (leaves)")


def _printed_unit(token: str) -> float:
    """One unit of the last printed digit of a float token ("2.21873e-09" -> 1e-14)."""
    mant, _, exp = token.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return 10.0 ** (int(exp or 0) - decimals)


def _split(text: str):
    """Text as (words between numbers, numbers with their start offsets)."""
    words, numbers, pos = [], [], 0
    for m in _NUMBER.finditer(text):
        words.append(_SPACES.sub(" ", text[pos:m.start()]))
        numbers.append((m.group(), m.start()))
        pos = m.end()
    words.append(_SPACES.sub(" ", text[pos:]))
    return words, numbers


def _compare_text(a: str, e: str, path: str):
    a_lines, e_lines = a.split("\n"), e.split("\n")
    if len(a_lines) != len(e_lines):
        _fail(path, f"{len(a_lines)} lines, expected {len(e_lines)}")
    for n, (la, le) in enumerate(zip(a_lines, e_lines), 1):
        where = f"{path} line {n}" if path else f"line {n}"
        wa, na = _split(la)
        we, ne = _split(le)
        if wa != we or len(na) != len(ne):
            _fail(where, f"text differs:\n  got      {la!r}\n  expected {le!r}")
        work = {m.start(1) for m in WORK_IN_TEXT.finditer(le)}
        for (ta, _), (te, start) in zip(na, ne):
            _compare_token(ta, te, start in work, where, la, le)


def _compare_token(ta: str, te: str, is_work: bool, where: str, la: str, le: str):
    is_int = re.fullmatch(r"[-+]?\d+", te) is not None and re.fullmatch(r"[-+]?\d+", ta) is not None
    if is_int and not is_work:
        ok = int(ta) == int(te)
    elif is_int:
        ok = close(float(ta), float(te), TOLERANCE["work"])
    else:
        unit = max(_printed_unit(ta), _printed_unit(te))
        ok = close(float(ta), float(te), TOLERANCE["solver"], unit * (1 + 1e-9))
    if not ok:
        _fail(where, f"number {ta} != {te}:\n  got      {la!r}\n  expected {le!r}")


def assert_matches(actual, expected: Expected):
    """Assert that ``actual`` (a JSON-like value or a text) matches a loaded fixture, by kind.

    Raises
    ------
    AssertionError
        naming the path of the first element that differs, its two values and the kind used.
    """
    if not isinstance(expected, Expected):
        raise TypeError("assert_matches takes a fixture loaded by load_json or load_text")
    _compare(actual, expected.value, "", "exact")
