"""Benchmark of the interval proof (exo_verify.lyapunov.proof) and of `exo-verify check`.

Prints, per proof, the number of boxes and the seconds; then a 5-joint certificate check (the
fixture joint and four exact homogeneity rescalings of it, L = 64, 1/64, 4096, 1/4096), the
independent replay against the time the prover took for the same joints; then the
speed of the vectorised outward-rounded numpy enclosure against the baseline a user would
otherwise write: a per-box loop with python-flint's arb balls (rigorous as well), measured on
the same boxes in the same run, with the ratio.

    /work/venv/bin/python benchmarks/bench_proof.py
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from fractions import Fraction as F
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from exo_verify.lyapunov import check  # noqa: E402
from exo_verify.lyapunov.certificate import read_certificate, write_certificate  # noqa: E402
from exo_verify.lyapunov.proof import prove  # noqa: E402
from exo_verify.lyapunov.proof.enclosure import Evaluator, IntervalPoly  # noqa: E402
from exo_verify.lyapunov.proof.field import derive  # noqa: E402

FIXTURE = ROOT / "tests" / "fixtures" / "dic_gf6_certificate.json"


def scaled(entry, L: F, joint: int) -> dict:
    """The DIC homogeneity law: gains (L^(2/3) k1, L^(1/2) k2, L k3), delta L, V(e / L)."""
    root6 = {F(64): F(2), F(1, 64): F(1, 2), F(4096): F(4), F(1, 4096): F(1, 4), F(1): F(1)}[L]
    g = entry["gains"]
    return dict(entry, joint=joint,
                gains={"k1": float(g["k1"] * root6 ** 4), "k2": float(g["k2"] * root6 ** 3),
                       "k3": float(g["k3"] * L)},
                delta=float(entry["delta"] * L),
                coefficients=[c / L ** sum(t.powers) for t, c in zip(entry["terms"], entry["coefficients"])],
                proof=None)


def arb_baseline(poly: IntervalPoly, lo, hi):
    """Per-box natural interval extension with python-flint arb (one Python loop iteration per box)."""
    from flint import arb, fmpq

    coeffs = [(A, arb(fmpq(c.numerator, c.denominator))) for A, c in poly.exact.items()]
    out = []
    for box_lo, box_hi in zip(lo, hi):
        u = [arb((box_lo[j] + box_hi[j]) / 2, (box_hi[j] - box_lo[j]) / 2) for j in range(3)]
        total = arb(0)
        for A, c in coeffs:
            total += c * u[0] ** A[0] * u[1] ** A[1] * u[2] ** A[2]
        out.append(float(total.upper()))
    return np.array(out)


def main() -> None:
    entry = read_certificate(FIXTURE)[0]
    print("== single proofs (fixture joint: DIC, gains 3/3/1.5, delta 1, 15 terms of degree 6)")
    res = prove(entry["controller"], entry["gains"], entry["delta"], entry["terms"], entry["coefficients"])
    print(f"prove: proven={res.proven} boxes={res.n_boxes} seconds={res.seconds:.2f} margin={res.margin:.4g}")
    sta = read_certificate(ROOT / "tests" / "fixtures" / "sta_gf5_certificate.json")[0]
    res = prove(sta["controller"], sta["gains"], sta["delta"], sta["terms"], sta["coefficients"])
    print(f"3-STA fixture (gains 15/1/4, delta 1, degree 5, exact |e1|^(-1/3) cancellation): "
          f"proven={res.proven} boxes={res.n_boxes} seconds={res.seconds:.2f} margin={res.margin:.4g}")

    entries = [scaled(entry, L, j + 1) for j, L in enumerate([F(1), F(64), F(1, 64), F(4096), F(1, 4096)])]
    t_prove = []
    for ent in entries:
        t0 = time.perf_counter()
        ent["proof"] = prove(ent["controller"], ent["gains"], ent["delta"], ent["terms"], ent["coefficients"])
        t_prove.append(time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "five.json")
        write_certificate(path, entries)
        size = os.path.getsize(path)
        t0 = time.perf_counter()
        results = check(read_certificate(path))
        total = time.perf_counter() - t0
    print(f"== check of a 5-joint certificate (exact rescalings of the fixture joint; file {size / 1e3:.0f} kB "
          f"with the proof trees): independent replay against the prover's own proof time")
    for item, tp in zip(results, t_prove):
        ent, r, problem = item.entry, item.result, item.problem
        print(f"joint {ent['joint']}: delta {ent['delta']:g}: replay ok={r.ok} leaves={r.n_leaves}; "
              f"prove {tp:.2f} s{'' if problem is None else ' ' + problem}")
    print(f"check total (replay of 5 joints): {total:.2f} s; proving them took {sum(t_prove):.2f} s "
          f"(ratio replay/prove {total / sum(t_prove):.2f}; requirement: check <= 60 s)")

    print("== enclosure speed: vectorised numpy (outward rounding) vs per-box arb loop (baseline)")
    d = derive("dic", entry["gains"], entry["delta"], entry["terms"], entry["coefficients"])
    ev = Evaluator(d)
    poly = ev.poly("W", (1, 1, 1), (1, 1, 1), 1, 1)
    rng = np.random.default_rng(0)
    n = 4000
    lo = rng.uniform(0.01, 0.9, (n, 3))
    lo[:, 2] = 1.0
    hi = lo + rng.uniform(0, 0.05, (n, 3))
    hi[:, 2] = 1.0
    t0 = time.perf_counter()
    for _ in range(5):
        np_hi = poly.natural(lo, hi)[1]
    t_np = (time.perf_counter() - t0) / 5
    t0 = time.perf_counter()
    arb_hi = arb_baseline(poly, lo[:1000], hi[:1000])
    t_arb = (time.perf_counter() - t0) * n / 1000
    tighter = np.mean(np_hi[:1000] <= arb_hi)
    print(f"{n} boxes, {len(poly.A)} monomials: numpy {t_np * 1e6 / n:.2f} us/box, arb loop "
          f"{t_arb * 1e6 / n:.1f} us/box, ratio {t_arb / t_np:.0f}x; the numpy upper bound is at least as "
          f"tight as arb's (ball powers) on {100 * tighter:.0f}% of the boxes")
    t0 = time.perf_counter()
    poly.enclose(lo, hi)
    t_mv = time.perf_counter() - t0
    print(f"mean-value enclosure (used by the prover): {t_mv * 1e6 / n:.2f} us/box")


if __name__ == "__main__":
    main()
