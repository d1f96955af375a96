"""Comparison of results with stored fixtures: exact where a quantity is exact, within a stated
tolerance where it is a float, and only by sign and order of magnitude where it depends on a
third-party optimiser.

This is the one place where a test compares its output with a file of ``tests/fixtures/regression``
(``tests/test_fixture_compare.py`` checks that no test reads those files otherwise, and that a
loaded fixture cannot be compared with ``==``).  A fixture test must not pass or fail with a
release of numpy, SciPy, CasADi or an LP solver, so every quantity is compared by its kind.

Why the solver kinds are loose: an LP whose optimum is not unique has a face of optimal points, and
another release of Clarabel or HiGHS returns another point of it (measured: between Clarabel 0.6
and 0.11 the coefficients of the same certificate differ by up to 30 %, the proof margins by a
factor 21, the exchange loop by one round); IPOPT (CasADi 3.6 against 3.8) ends the local search of
the paper's conditions in other local optima.  What the pipeline computes *from* exact inputs is
compared exactly elsewhere: ``test_check_output_unchanged`` replays the fixture certificates'
exact coefficients and recorded trees, box counts and bounds to the printed digit, and
``tests/test_interval_proof.py`` re-proves fixed exact certificates.

Kinds of quantity and how two values a (the result) and e (the fixture) match:

========= =================================== =================================================
kind      rule                                what it covers
========= =================================== =================================================
exact     equal                               strings (outside the numbers in them), booleans,
                                              None, dictionary keys, list lengths, integers that
                                              are functions of exact inputs (joints, exit
                                              statuses, terms, verdict counts, replayed boxes)
computed  ``|a - e| <= 1e-9 max(|a|, |e|)``    floats computed from exact inputs by closed forms
                                              (gains, Delta, the map's logarithmic grids): only
                                              the last bits of libm or numpy may differ
solver    same sign, ``|log(|a| / |e|)| <=    floats that depend on an LP solution (margins,
          log 100``; in a list, every entry   coefficients of V and what is evaluated from them:
          finite and the largest magnitudes   sampled extrema of V and V-dot, the worst sample,
          within a factor 100                 interval bounds, bracket ends)
work      ``|a - e| <= 0.5 max(|a|, |e|)``     integers counting work downstream of an LP
                                              solution (LP rounds, working points, proof boxes,
                                              bracket searches, block jobs) and the leaves of a
                                              recorded proof tree (its shape is not compared)
nlp       keys exact; values only by type     the paper's conditions (``paper_conditions``):
          (text, finite number or null)       a local NLP search by IPOPT
printed   integers exact ("N boxes": work);   numbers inside printed text of a pipeline run;
          floats by the solver rule; the      the JSON fixture of the same run checks each
          paper's conditions masked           number by its own kind
printed,  integers exact; floats within one   numbers printed by a deterministic command
exact     unit of the last printed digit      (``check`` of a fixed certificate)
          plus 1e-9 relative
========= =================================== =================================================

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

#: relative tolerance of the kinds compared by ``|a - e| <= rel max(|a|, |e|)``; see the module docstring
TOLERANCE = {"exact": 0.0, "computed": 1e-9, "work": 0.5}
#: the factor within which two solver-dependent values of the same sign match
SOLVER_FACTOR = 100.0

#: keys whose numbers are of the solver kind (floats) or the work kind (integers)
SOLVER_KEYS = frozenset({"lp_margin", "min_V", "max_worst_Vdot", "worst_point_x", "margin", "v_min", "vdot_max",
                         "coefficients", "proven", "refuted", "ratio"})
WORK_KEYS = frozenset({"rounds", "working_points", "n_boxes", "searches", "proofs", "points_proven_by_blocks",
                       "block_proof_jobs", "blocks_proven_by_a_common_certificate", "points_run_one_by_one",
                       "of_which_proven_by_a_neighbours_certificate"})
#: keys holding a recorded proof tree (compared by its number of leaves, work kind)
TREE_KEYS = frozenset({"tree"})
#: keys whose subtree is the result of a local NLP search (nlp kind)
NLP_KEYS = frozenset({"paper_conditions"})
#: printed phrases that report the paper's conditions (an NLP result), masked in pipeline text
PAPER_TEXT = (re.compile(r"(?:not evaluable|fail|pass(?:es)?) \((?:evaluable part|best margin)[^)]*\)"),
              re.compile(r"(paper conditions: ).*$", re.M))
#: printed integers of the work kind: the count before "boxes" in a line that is not a replay
WORK_IN_TEXT = re.compile(r"(?<!replay of )\b(\d+) boxes\b")

_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
_TIME = re.compile(r"\d+(\.\d+)? s\b")
_SPACES = re.compile(r" +")


class Expected:
    """A loaded fixture: compared only by :func:`assert_matches`, never by ``==``."""

    __slots__ = ("value", "name", "printed")

    def __init__(self, value, name: str, printed: str = "solver"):
        # printed: the rule for numbers in its text, "solver" (a pipeline run) or "exact" (a deterministic command)
        self.value, self.name, self.printed = value, name, printed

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
    """A JSON fixture of a pipeline run, with ``{EXAMPLES}`` resolved and ``seconds`` fields dropped."""
    text = fixture_path(name).read_text().replace("{EXAMPLES}", str(EXAMPLES))
    return Expected(_drop_seconds(json.loads(text)), name)


def load_text(name: str, printed: str = "solver") -> Expected:
    """A text fixture, with ``{EXAMPLES}`` resolved and wall-clock figures normalised; ``printed`` is
    "solver" for the output of a pipeline run, "exact" for that of a deterministic command."""
    if printed not in ("solver", "exact"):
        raise ValueError(f"printed: solver or exact, not {printed!r}")
    text = normalise_text(fixture_path(name).read_text().replace("{EXAMPLES}", str(EXAMPLES)))
    return Expected(text, name, printed)


def load_output(name: str, printed: str = "exact") -> tuple[Expected, int]:
    """A fixture of printed lines whose last line is the exit status: (the lines, the status)."""
    lines = load_text(name, printed).value.splitlines()
    return Expected("\n".join(lines[:-1]) + "\n", name, printed), int(lines[-1])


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


def _all(checks):
    """Run every check; one AssertionError listing every failure (so a fixture test shows all
    differences at once, not the first)."""
    errors = []
    for check in checks:
        try:
            check()
        except AssertionError as exc:
            errors.append(str(exc))
    if errors:
        raise AssertionError("\n".join(errors))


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


def _same_magnitude(a: float, e: float) -> bool:
    """The solver rule: same sign (zero only with zero) and within a factor SOLVER_FACTOR."""
    if not (math.isfinite(a) and math.isfinite(e)):
        return close(a, e, 0.0)
    if a == 0 or e == 0:
        return a == e
    return (a > 0) == (e > 0) and abs(math.log(abs(a) / abs(e))) <= math.log(SOLVER_FACTOR)


def _compare_number(a, e, kind: str, path: str):
    if isinstance(e, bool) or isinstance(a, bool):
        if a is not e:
            _fail(path, f"{a!r} != {e!r}")
        return
    if kind == "solver":
        if not _same_magnitude(float(a), float(e)):
            _fail(path, f"{a!r} != {e!r} (solver kind: same sign, within a factor {SOLVER_FACTOR:g})")
        return
    if isinstance(e, int) and isinstance(a, int) and kind != "work":
        if a != e:
            _fail(path, f"{a} != {e} (exact)")
        return
    kind = "computed" if kind == "exact" else kind
    if not close(float(a), float(e), TOLERANCE[kind]):
        _fail(path, f"{a!r} != {e!r} ({kind} kind, rel {TOLERANCE[kind]:g})")


def _kind_of(key: str, inherited: str) -> str:
    if key in NLP_KEYS:
        return "nlp"
    if key in SOLVER_KEYS:
        return "solver"
    if key in WORK_KEYS:
        return "work"
    return inherited


def _compare_nlp(a, e, path: str):
    """The nlp kind: the same keys and list lengths; leaves only by type."""
    if isinstance(e, dict):
        if not isinstance(a, dict) or set(a) != set(e):
            _fail(path, f"keys differ: expected {sorted(e)}, got {sorted(a) if isinstance(a, dict) else a!r}")
        _all([lambda k=k: _compare_nlp(a[k], e[k], f"{path}.{k}") for k in e])
    elif isinstance(e, list):
        if not isinstance(a, list) or len(a) != len(e):
            _fail(path, f"expected a list of {len(e)}, got {a!r:.80}")
        _all([lambda i=i: _compare_nlp(a[i], e[i], f"{path}[{i}]") for i in range(len(e))])
    elif e is None or isinstance(e, (int, float)) and not isinstance(e, bool):
        if not (a is None or isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a)):
            _fail(path, f"expected a finite number or null, got {a!r}")
    elif type(a) is not type(e):
        _fail(path, f"expected a {type(e).__name__}, got {a!r}")


def _compare_list(a, e, path: str, kind: str, printed: str):
    if not isinstance(a, list) or len(a) != len(e):
        _fail(path, f"expected a list of {len(e)}, got {a!r:.80}")
    nums = [_as_number(x) for x in e]
    if kind == "solver" and e and all(n is not None for n in nums):
        got = [_as_number(x) for x in a]
        if any(g is None or not math.isfinite(g) for g in got):
            _fail(path, f"expected finite numbers, got {a!r:.80}")
        if not _same_magnitude(max(map(abs, got)), max(map(abs, nums))):
            _fail(path, f"largest magnitude {max(map(abs, got))!r} != {max(map(abs, nums))!r} "
                        f"(solver kind: within a factor {SOLVER_FACTOR:g})")
        return
    _all([lambda i=i, x=x, y=y: _compare(x, y, f"{path}[{i}]", kind, printed) for i, (x, y) in enumerate(zip(a, e))])


def _compare(a, e, path: str, kind: str, printed: str):
    if kind == "nlp":
        _compare_nlp(a, e, path)
        return
    if isinstance(e, dict):
        if not isinstance(a, dict):
            _fail(path, f"expected a mapping, got {type(a).__name__}")
        if set(a) != set(e):
            _fail(path, f"keys differ: missing {sorted(set(e) - set(a))}, extra {sorted(set(a) - set(e))}")

        def child(key):
            sub = f"{path}.{key}" if path else str(key)
            if key in TREE_KEYS and e[key] is not None:
                _compare_tree(a[key], e[key], sub)
            else:
                _compare(a[key], e[key], sub, _kind_of(key, kind), printed)
        _all([lambda key=key: child(key) for key in e])
    elif isinstance(e, list):
        _compare_list(a, e, path, kind, printed)
    elif isinstance(e, str):
        if kind == "solver" and _as_number(e) is not None and _as_number(a) is not None:
            _compare_number(_as_number(a), _as_number(e), kind, path)
        elif not isinstance(a, str):
            _fail(path, f"expected text, got {a!r}")
        else:
            _compare_text(a, e, path, printed)
    elif e is None or isinstance(e, bool):
        if a is not e:
            _fail(path, f"{a!r} != {e!r}")
    elif isinstance(e, (int, float)):
        if isinstance(a, bool) or not isinstance(a, (int, float)):
            _fail(path, f"expected a number, got {a!r}")
        _compare_number(a, e, kind, path)
    else:
        _fail(path, f"unsupported fixture value {e!r}")


def _compare_tree(a, e, path: str):
    if not isinstance(a, dict) or set(a) != set(e):
        _fail(path, "proof tree record differs in its fields")
    for key in e:
        if key != "roots":
            _compare(a[key], e[key], f"{path}.{key}", "exact", "exact")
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


def _mask(text: str) -> str:
    for pattern in PAPER_TEXT:
        text = pattern.sub(lambda m: (m.group(1) if m.groups() else "") + "<an NLP result>", text)
    return text


def _compare_text(a: str, e: str, path: str, printed: str = "exact"):
    if printed == "solver":
        a, e = _mask(a), _mask(e)
    a_lines, e_lines = a.split("\n"), e.split("\n")
    if len(a_lines) != len(e_lines):
        _fail(path, f"{len(a_lines)} lines, expected {len(e_lines)}")

    def line(n, la, le):
        where = f"{path} line {n}" if path else f"line {n}"
        wa, na = _split(la)
        we, ne = _split(le)
        if wa != we or len(na) != len(ne):
            _fail(where, f"text differs:\n  got      {la!r}\n  expected {le!r}")
        work = {m.start(1) for m in WORK_IN_TEXT.finditer(le)} if printed == "solver" else set()
        for (ta, _), (te, start) in zip(na, ne):
            if not _token_matches(ta, te, start in work, printed):
                _fail(where, f"number {ta} != {te} (printed, {printed}):\n  got      {la!r}\n  expected {le!r}")
    _all([lambda n=n, la=la, le=le: line(n, la, le) for n, (la, le) in enumerate(zip(a_lines, e_lines), 1)])


def _token_matches(ta: str, te: str, is_work: bool, printed: str) -> bool:
    if re.fullmatch(r"[-+]?\d+", te) and re.fullmatch(r"[-+]?\d+", ta):
        return close(float(ta), float(te), TOLERANCE["work"]) if is_work else int(ta) == int(te)
    if printed == "solver":
        return _same_magnitude(float(ta), float(te))
    unit = max(_printed_unit(ta), _printed_unit(te))
    return close(float(ta), float(te), 1e-9, unit * (1 + 1e-9))


def assert_matches(actual, expected: Expected):
    """Assert that ``actual`` (a JSON-like value or a text) matches a loaded fixture, by kind.

    Raises
    ------
    AssertionError
        naming the path of every element that differs, its two values and the rule used.
    """
    if not isinstance(expected, Expected):
        raise TypeError("assert_matches takes a fixture loaded by load_json, load_text or load_output")
    _compare(actual, expected.value, "", "exact", expected.printed)
