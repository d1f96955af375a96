"""Benchmark and evidence of the Delta bracket (``exo-verify bracket``).

Prints, for the paper's Table 1 (both controllers, every joint) and for the published gain sets
of other third-order sliding-mode papers listed in PUBLISHED:

1. per joint: the proven end (largest Delta with an interval proof, and its family; with the Delta
   asked, as ``exo-verify bracket`` passes it from the gains file: a proof is tried there when it lies
   above the bisection's proven end), the refuted
   end (k3 by the necessary condition, or a divergence witness), their ratio, and whether the
   independent checker confirms both ends (the proof tree replayed with exact arithmetic, the
   witness replayed by scipy's solve_ivp with its own transcription of the laws);
2. the wall time of each 5-joint bracket on the local pool (target <= 60 s on 2 cores);
3. the baseline a user would otherwise run for one joint: bisection in log Delta of the interval
   proof itself, richest family, from k3 / 100 to k3, to the same 1 % (same run, ratio);
4. the 6-joint UR5 gains (examples/gains/ur5_dic.yaml) on the local pool, with the bracket's searches
   (``defaults.BRACKET_SEARCH``: the searches that locate the end re-solve each round's LP by HiGHS'
   dual simplex from the last basis) and with Clarabel's interior point from scratch in every search
   (``search={}``, the searches of before), same run, both ends and the wall-time ratio (targets: at
   most 90 s, issue 30, and 60 s, issue 28, on 2 cores).

Usage: python benchmarks/bench_bracket.py [--quick | --ur5]
(--quick: Table 1 DIC only, no baseline; --ur5: part 4 only)
Writes the figures as JSON to benchmarks/results/bracket.json.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from exo_verify.gains import GainSet, load_gains  # noqa: E402
from exo_verify.lyapunov.bracket import bracket_gains  # noqa: E402
from exo_verify.lyapunov.bracket_certificate import write_bracket_certificate  # noqa: E402
from exo_verify.lyapunov.certificate import read_certificate_full  # noqa: E402
from exo_verify.lyapunov.certify import prove_certificate, search_certificate  # noqa: E402
from exo_verify.lyapunov.checker import check_brackets  # noqa: E402

#: Published gain sets of other papers, in this tool's form (DIC: u = -k1[e1]^(1/3) - k2[e2]^(1/2) + L,
#: L' = -k3 sign(e1)), with the Delta the source uses.  Transcribed from the public repository
#: MartinZapf/GF-Lyapunov (config/pid-like.json, src/gf_framework/systems/pidsmc.py), which cites the paper.
PUBLISHED = [
    {"name": "PID-like CSMC D1", "controller": "dic", "gains": {"k1": [2.7], "k2": [5.345], "k3": [1.1]},
     "delta": 1.0,
     "source": "U. Perez-Ventura, J. Mendoza-Avila, L. Fridman, PID-like continuous sliding-mode controller "
               "(2021), gains (lambda1, lambda2, lambda3) = (2.7, 1069/200, 1.1) at Delta = 1"},
]


def _gainset(item) -> GainSet:
    return GainSet(item["controller"], {k: list(v) for k, v in item["gains"].items()}, [item["delta"]] *
                   len(item["gains"]["k1"]), item["name"])


def _cases(quick: bool):
    cases = [("Table 1 DIC", load_gains(ROOT / "examples" / "gains" / "table1_dic.yaml"))]
    if not quick:
        cases.append(("Table 1 3-STA", load_gains(ROOT / "examples" / "gains" / "table1_3sta.yaml")))
        cases += [(p["name"], _gainset(p)) for p in PUBLISHED]
    return cases


def _confirm(gs, brackets) -> list:
    """Both ends of every bracket replayed by the independent checker, through a certificate file."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bracket.json"
        write_bracket_certificate(path, gs.controller, [(j + 1, gs.joint(j), b) for j, b in enumerate(brackets)])
        _, read = read_certificate_full(path)
        return [c.ok for c in check_brackets(read)]


def _asked(gs):
    """The Delta asked per joint (the gains file's, or the source's for a published set), as the
    ``bracket`` command passes it: a proof is tried there when it lies above the proven end."""
    return None if gs.delta is None or isinstance(gs.delta, str) else [float(d) for d in gs.delta]


def part_brackets(quick: bool) -> list:
    print("== 1-2. brackets (proven / refuted Delta), confirmed by the independent checker ==")
    print("| gains | joint | k1 | k2 | k3 | proven Delta (family) | refuted Delta (by) | ratio | both ends confirmed |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    for name, gs in _cases(quick):
        t0 = time.perf_counter()
        brackets = bracket_gains(gs, asked=_asked(gs))
        wall = time.perf_counter() - t0
        t1 = time.perf_counter()
        ok = _confirm(gs, brackets)
        t_check = time.perf_counter() - t1
        for j, (b, c) in enumerate(zip(brackets, ok)):
            g = gs.joint(j)
            p = "none" if b.proven.delta is None else f"{b.proven.delta:.4g} ({b.proven.family})"
            ratio = "-" if b.ratio is None else f"{b.ratio:.3g}"
            print(f"| {name} | {j + 1} | {g['k1']:g} | {g['k2']:g} | {g['k3']:g} | {p} | {b.refuted:.4g} "
                  f"({b.refuted_by}) | {ratio} | {'yes' if c else 'NO'} |")
            rows.append({"set": name, "joint": j + 1, "gains": g, **b.to_json(), "confirmed": c})
        print(f"<!-- {name}: {gs.n_joints} joint(s) bracketed in {wall:.1f} s wall; checked in {t_check:.1f} s -->")
        rows.append({"set": name, "wall_seconds": wall, "check_seconds": t_check})
    return rows


def part_baseline() -> dict:
    print("\n== 3. baseline: bisection of the proof itself (gf8, k3/100 .. k3, 1 %), DIC Table 1 joint 4 ==")
    g = {"k1": 37.3, "k2": 16.2, "k3": 28.2}
    t0 = time.perf_counter()
    lo, hi, proofs = g["k3"] / 100, g["k3"], 0
    while hi / lo > 1.01:
        mid = (lo * hi) ** 0.5
        cs = search_certificate("dic", "gf8", g, mid)
        pr = prove_certificate("dic", g, mid, cs.terms, cs.coefficients)[0] if cs.found else None
        proofs += 1
        lo, hi = (mid, hi) if (pr is not None and pr.proven) else (lo, mid)
    t_base = time.perf_counter() - t0
    gs = GainSet("dic", {k: [v] for k, v in g.items()}, [1.0], "joint 4")
    t0 = time.perf_counter()
    b = bracket_gains(gs)[0]
    t_ours = time.perf_counter() - t0
    print(f"baseline: proven {lo:.4g} after {proofs} search+proof steps in {t_base:.1f} s | bracket: proven "
          f"{b.proven.delta:.4g}, refuted {b.refuted:.4g} in {t_ours:.1f} s | ratio baseline/bracket "
          f"{t_base / t_ours:.1f}x")
    return {"baseline_seconds": t_base, "baseline_proven": lo, "bracket_seconds": t_ours,
            "bracket_proven": b.proven.delta}


def _ur5_bracket(search):
    """(wall seconds, brackets) of the UR5 gains on the local pool with the searches' options ``search``."""
    gs = load_gains(ROOT / "examples" / "gains" / "ur5_dic.yaml")
    t0 = time.perf_counter()
    brackets = bracket_gains(gs, search=search)
    return time.perf_counter() - t0, brackets


def part_ur5() -> dict:
    from exo_verify.defaults import BRACKET_SEARCH

    print("\n== 4. the 6-joint UR5 gains: the bracket's searches against Clarabel from scratch (same run) ==")
    t_new, new = _ur5_bracket(dict(BRACKET_SEARCH))
    t_old, old = _ur5_bracket({})
    print("| joint | proven (bracket searches) | proven (Clarabel searches) | refuted |")
    print("|---|---|---|---|")
    for j, (a, b) in enumerate(zip(new, old), 1):
        print(f"| {j} | {a.proven.delta:.4g} ({a.proven.family}) | {b.proven.delta:.4g} ({b.proven.family}) | "
              f"{a.refuted:.4g} ({a.refuted_by}) |")
    print(f"wall: {t_new:.1f} s with {BRACKET_SEARCH}, {t_old:.1f} s with Clarabel from scratch; ratio "
          f"{t_old / t_new:.2f}x")
    return {"search": dict(BRACKET_SEARCH), "seconds": t_new, "clarabel_seconds": t_old,
            "proven": [b.proven.delta for b in new], "clarabel_proven": [b.proven.delta for b in old],
            "refuted": [b.refuted for b in new]}


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    t0 = time.perf_counter()
    if "--ur5" in sys.argv:
        out = {"ur5": part_ur5()}
    else:
        out = {"brackets": part_brackets(quick)}
    if not quick and "--ur5" not in sys.argv:
        out["baseline"] = part_baseline()
        out["ur5"] = part_ur5()
    out["total_seconds"] = time.perf_counter() - t0
    dest = ROOT / "benchmarks" / "results"
    dest.mkdir(exist_ok=True)
    path = dest / "bracket.json"
    if "--ur5" in sys.argv and path.exists():          # part 4 alone updates its own entry only
        out = {**json.loads(path.read_text()), "ur5": out["ur5"]}
    path.write_text(json.dumps(out, indent=1, default=str) + "\n")
    print(f"\ntotal {out['total_seconds']:.1f} s; figures in {dest / 'bracket.json'}")
