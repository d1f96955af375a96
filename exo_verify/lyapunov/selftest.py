"""``exo-verify selftest``: the IEEE 1788 (ITF1788) test vectors against both interval cores.

Cores:

* ``float64`` -- :mod:`exo_verify.intervals`, the prover's numpy arithmetic with outward rounding;
* ``exact`` -- :mod:`exo_verify.lyapunov.independent.exact_intervals`, the independent checker's
  exact rational arithmetic (run with ``fractions.Fraction`` ends and, when python-flint is
  installed, with ``flint.fmpq`` ends; a vector passes only if both pass).

**Containment reading.**  A vector ``op ARGS = TIGHT`` passes when the core's result contains TIGHT
(tightness is not required).  Interval literals are the float64 hull of the written numbers (lo
rounded down, hi up, see :mod:`.itl`).  The float64 core gets those floats; its result must satisfy
lo <= TIGHT.lo and hi >= TIGHT.hi.  The exact core gets the same floats as exact rationals; its
exact result, rounded outward to float64 (lo down, hi up), must contain TIGHT.  An empty TIGHT is
contained in every result.  A NaN end of the float64 core is read as an infinite end (no
information: the package's convention, :func:`exo_verify.intervals.clean`); such results are
counted (``nan_ends``), and one from bounded inputs (``nan_from_bounded_inputs``, which the module
says cannot happen) fails the vector.

**Skipped** (with a reason): operations a core does not implement, decorated or NaI vectors (the
cores have no decorations), empty inputs (neither core represents the empty set), unbounded
inputs for the exact core, and inputs outside a function's stated domain (``pown`` with a negative
exponent for the exact core, ``mul_nonneg``'s inputs in [0, inf), ...).  Counts are per
(vector, function) run: an ITF1788 operation can be served by several functions of a core.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from fractions import Fraction
from importlib import resources

import numpy as np

from .. import intervals as iv
from .itl import Vector, float_down, float_up, read_itl
from .platform_checks import PlatformCheck, run_platform_checks
from .selftest_cores import EXACT_FUNCTIONS, FLOAT_FUNCTIONS, Skip, exact_outcome, float_outcome, vector_arguments

#: failures kept per operation (with the vector's text) in the report
KEEP_FAILURES = 5


@dataclass
class Tally:
    """Outcome counts of one function of one core; ``tight`` counts passes equal to TIGHT."""

    itf_op: str
    passed: int = 0
    failed: int = 0
    skipped: int = 0
    tight: int = 0
    nan_ends: int = 0
    nan_from_bounded: int = 0
    skip_reasons: Counter = field(default_factory=Counter)
    failures: list = field(default_factory=list)
    nan_examples: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"itf_op": self.itf_op, "passed": self.passed, "failed": self.failed, "skipped": self.skipped,
                "tight": self.tight, "nan_ends": self.nan_ends, "nan_from_bounded_inputs": self.nan_from_bounded,
                "skip_reasons": dict(self.skip_reasons), "failures": self.failures,
                "nan_from_bounded_examples": self.nan_examples}


@dataclass
class CoreReport:
    """The tallies of one core: ``operations`` by function name; ``not_implemented`` counts vectors
    of ITF1788 operations the core has no function for (all skipped)."""

    name: str
    module: str
    operations: dict
    not_implemented: Counter

    @property
    def passed(self) -> int:
        return sum(t.passed for t in self.operations.values())

    @property
    def failed(self) -> int:
        return sum(t.failed for t in self.operations.values())

    @property
    def skipped(self) -> int:
        return sum(t.skipped for t in self.operations.values()) + sum(self.not_implemented.values())

    def skip_reasons(self) -> Counter:
        total = Counter({"operation not implemented": sum(self.not_implemented.values())})
        for t in self.operations.values():
            total.update(t.skip_reasons)
        return +total

    def as_dict(self) -> dict:
        return {"module": self.module, "passed": self.passed, "failed": self.failed, "skipped": self.skipped,
                "skip_reasons": dict(self.skip_reasons()),
                "operations": {k: t.as_dict() for k, t in self.operations.items()},
                "not_implemented": dict(self.not_implemented.most_common())}


@dataclass
class SelftestReport:
    """Everything ``exo-verify selftest`` prints; ``ok`` when no vector and no platform check failed."""

    files: list
    n_vectors: int
    cores: list
    platform: list

    @property
    def ok(self) -> bool:
        return all(c.failed == 0 for c in self.cores) and all(p.passed for p in self.platform)

    def as_dict(self) -> dict:
        return {"passed": self.ok, "files": self.files, "vectors": self.n_vectors,
                "cores": {c.name: c.as_dict() for c in self.cores},
                "platform": [{"name": p.name, "passed": p.passed, "detail": p.detail} for p in self.platform]}


# --- the runner ---------------------------------------------------------------------------------

def _hex(x):
    return None if x is None else float(x).hex()


def _hex_pair(result) -> str:
    return f"[{_hex(result[0])}, {_hex(result[1])}]"


def _record(tally: Tally, vec: Vector, result, note: str) -> None:
    tally.failed += 1
    if len(tally.failures) < KEEP_FAILURES:
        tally.failures.append({"where": vec.where, "vector": vec.text, "result": [_hex(result[0]), _hex(result[1])],
                               **({"note": note} if note else {})})


def _tight(vec: Vector):
    res = vec.results[0]
    return None if res.empty else res.floats()


def _run_core(name: str, module: str, table: dict, vectors: list, exact: bool) -> CoreReport:
    ops = {fn: Tally(op) for op, rows in table.items() for fn, _ in rows}
    not_implemented = Counter()
    for vec in vectors:
        if vec.op not in table:
            not_implemented[vec.op] += 1
            continue
        for fn, evaluate in table[vec.op]:
            tally = ops[fn]
            try:
                xs, k, unbounded = vector_arguments(vec, exact)
                if exact:
                    ok, tight, result, note = exact_outcome(evaluate, xs, k, _tight(vec))
                else:
                    with np.errstate(all="ignore"):
                        ok, tight, result, nan = float_outcome(evaluate, xs, k, _tight(vec))
                    note = "a NaN end, read as unbounded" if nan else ""
                    tally.nan_ends += nan
                    tally.nan_from_bounded += nan and not unbounded
                    if nan and not unbounded:
                        ok, note = False, "a NaN end from bounded inputs"
                    if nan and not unbounded and len(tally.nan_examples) < KEEP_FAILURES:
                        tally.nan_examples.append(f"{vec.where}: {vec.text} -> {_hex_pair(result)}")
            except Skip as why:
                tally.skipped += 1
                tally.skip_reasons[str(why)] += 1
                continue
            if ok:
                tally.passed += 1
                tally.tight += tight
            else:
                _record(tally, vec, result, note)
    return CoreReport(name, module, ops, not_implemented)


def check_fraction_interval(vectors: list) -> Tally:
    """``intervals.fraction_interval`` on every finite literal end of every vector: it must give
    floats lo <= c <= hi (tight: the neighbouring floats of the exact rational c)."""
    tally = Tally("literal")
    for vec in vectors:
        ends = [e for v in vec.args + vec.results if v.kind == "interval" for e in (v.lo, v.hi)
                if isinstance(e, Fraction)]
        if not ends:
            tally.skipped += 1
            tally.skip_reasons["no finite literal"] += 1
            continue
        pairs = [(c, iv.fraction_interval(c)) for c in ends]
        bad = [(c, r) for c, r in pairs if not r[0] <= c <= r[1]]  # exact float-Fraction comparisons
        if bad:
            _record(tally, vec, bad[0][1], f"fraction_interval({bad[0][0]}) misses it")
            continue
        tally.passed += 1
        tally.tight += all(r == (float_down(c), float_up(c)) for c, r in pairs)
    return tally


def default_itl_files() -> list:
    """The shipped ITF1788 files (``exo_verify/data/itf1788/*.itl``), sorted by name."""
    folder = resources.files("exo_verify") / "data" / "itf1788"
    return sorted(str(p) for p in folder.iterdir() if p.name.endswith(".itl"))


def run_selftest(paths=None, platform: bool = True) -> SelftestReport:
    """Read the ITL files ``paths`` (default: :func:`default_itl_files`), run every vector on both
    cores and (``platform``) the floating-point platform checks.  InputError on a bad file."""
    paths = [str(p) for p in (paths or default_itl_files())]
    vectors = [v for p in paths for v in read_itl(p)]
    float_core = _run_core("float64", "exo_verify.intervals", FLOAT_FUNCTIONS, vectors, exact=False)
    float_core.operations["fraction_interval"] = check_fraction_interval(vectors)
    exact_core = _run_core("exact", "exo_verify.lyapunov.independent.exact_intervals", EXACT_FUNCTIONS,
                           vectors, exact=True)
    checks: list[PlatformCheck] = run_platform_checks() if platform else []
    return SelftestReport(paths, len(vectors), [float_core, exact_core], checks)


def _reasons(counter: Counter) -> str:
    return ", ".join(f"{r} {n}" for r, n in counter.most_common())


def format_report(report: SelftestReport) -> str:
    """The text report: one line per core and function, the platform checks, a final verdict line."""
    lines = []
    for core in report.cores:
        for fn, t in core.operations.items():
            why = f" ({_reasons(t.skip_reasons)})" if t.skip_reasons else ""
            if t.nan_ends:
                why += (f"; {t.nan_ends} result(s) with a NaN end read as unbounded, "
                        f"{t.nan_from_bounded} from bounded inputs")
            lines.append(f"{core.name:7s} {t.itf_op + ' -> ' + fn:28s} passed {t.passed:4d}  failed {t.failed:3d}  "
                         f"skipped {t.skipped:4d}{why}")
            lines += [f"        FAILED {f['where']}: {f['vector']} -> [{f['result'][0]}, {f['result'][1]}]"
                      f"{' (' + f['note'] + ')' if f.get('note') else ''}" for f in t.failures]
            lines += [f"        NaN end from bounded inputs: {e}" for e in t.nan_examples]
        ni = core.not_implemented
        if ni:
            shown = ", ".join(f"{op} {n}" for op, n in ni.most_common(6))
            more = f", ... ({len(ni)} operations)" if len(ni) > 6 else ""
            lines.append(f"{core.name:7s} {'not implemented':28s} skipped {sum(ni.values())}: {shown}{more}")
    for p in report.platform:
        lines.append(f"platform {p.name:22s} {'PASS' if p.passed else 'FAIL'}: {p.detail}")
    cores = "; ".join(f"{c.name} core {c.passed} passed, {c.failed} failed, {c.skipped} skipped" for c in report.cores)
    n_ok = sum(p.passed for p in report.platform)
    lines.append(f"selftest {'PASSED' if report.ok else 'FAILED'}: {report.n_vectors} vectors from "
                 f"{len(report.files)} file(s); {cores}; platform {n_ok} of {len(report.platform)} checks passed")
    return "\n".join(lines)
