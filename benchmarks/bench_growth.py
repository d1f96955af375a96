"""How the cost grows with the work: arm size, Lyapunov-candidate degree, region-map grid.

Prints three tables, then the same as Markdown (with the command that produced them), and
writes the figures to ``benchmarks/results/growth.json`` (:func:`figures.write_figures`):

1. **Model** -- for serial arms of k = 2..7 joints: CasADi instruction counts after CSE
   (``Function.n_instructions()``) of the nominal forward dynamics, M, C, G and inverse
   dynamics, seconds to derive the model (``build_model``) and nanoseconds per call of the
   generated C forward dynamics in a tight C loop (``bench_model``'s C loop: gcc -O2, one state
   perturbed per call, here timed in process CPU time; the fastest of >= 5 runs).

   The arms: the shipped robot ``exo_verify/data/exo5.yaml`` read as a mapping
   (``exo_verify.validation.read_yaml``), its ``links`` list cut after link k for k = 2..5
   (k = 5 is the shipped robot itself), and for k = 6, 7 extended by copies of link 5 (the hand
   segment: DH a = 0.189 m, d = 0, offset = 0, mass 0.75 kg, COM (-0.0938196, 0, 0) m, its
   inertia tensor, limits +-75 deg, uncertainty 10 % / 5 % / 10 %) named ``extra_joint_6`` and
   ``extra_joint_7``; link 6's copy has DH alpha = +pi/2 instead of 0 (so joint 7 turns about an
   axis perpendicular to joints 4-6, which are parallel), link 7's keeps alpha = 0.  Every
   description goes through the package's own ``robot_from_dict`` and ``build_model``.

2. **Proof** -- one fixed joint (default: DIC, paper Table 1 joint 3, k1 = 28.5, k2 = 20.2,
   k3 = 25.3, Delta = 1.0 as in examples/gains/table1_dic.yaml), per candidate family gfM
   (M = homogeneous degree): number of terms, LP + exchange rounds, seconds of
   ``search_certificate`` (LP + exchange + exact coefficients + dense re-check), boxes and
   seconds of ``prove_certificate`` (the interval proof, default budget), margin and verdict.
   gf4 certifies none of the Table 1 joints at any Delta tried (its row shows the search cost
   of a failure); gf5..gf8 prove joint 3.  Seconds: minimum over the repeats, after one untimed
   search (and proof) with the paper family, so the first row does not pay the imports.

3. **Map** -- wall time of ``region_map("dic", 1.0, 2.0, (0.5, 40.0), (0.3, 15.0), n, n)``
   (default families, proof on, local process pool of ``exo_verify.parallel.default_workers()``
   workers) against the grid size n; the map also verifies the 5 paper points, so it runs
   n^2 + 5 jobs; seconds per job = wall / (n^2 + 5).  Each call starts its own process pool, so
   the wall time includes a constant start-up (worker imports), which weighs on the small grids.
   The 1-minute load average after each row is printed beside it: on a shared machine it
   explains most of the scatter of s/job.

Run:  python benchmarks/bench_growth.py [--quick] [--joints 2,3,5,7] [--families gf5,gf8] [--map-n 4,6]
``--quick`` (under a minute on 2 idle cores): joints 2, 3, 5, 7, families gf5, gf6, gf8, map n = 3, 4, 6,
one repeat.  Full mode: joints 2..7, families gf4..gf8, map n = 4, 6, 8, 12, 20, 40, three
repeats (map: three for n <= 8, one above).
"""

from __future__ import annotations

import argparse
import copy
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_model import C_LOOP  # noqa: E402
from figures import machine, write_figures  # noqa: E402

JOINT3 = {"k1": 28.5, "k2": 20.2, "k3": 25.3}     # DIC, paper Table 1, joint 3 (table1_dic.yaml)
MAP_ARGS = ("dic", 1.0, 2.0, (0.5, 40.0), (0.3, 15.0))
FULL = {"joints": [2, 3, 4, 5, 6, 7], "families": ["gf4", "gf5", "gf6", "gf7", "gf8"],
        "map_n": [4, 6, 8, 12, 20, 40], "repeats": 3}
QUICK = {"joints": [2, 3, 5, 7], "families": ["gf5", "gf6", "gf8"], "map_n": [3, 4, 6], "repeats": 1}


def arm_description(k: int):
    """The shipped 5-DOF robot cut after link k (k <= 5) or extended to k <= 7 joints (module docstring)."""
    from exo_verify.symbolic_model.robot import default_robot_path, robot_from_dict
    from exo_verify.validation import read_yaml

    if not 1 <= k <= 7:
        raise ValueError(f"k = {k}: arms of 1..7 joints only")
    data = copy.deepcopy(read_yaml(default_robot_path(), "robot file"))
    links = data["links"][:k]
    for i in range(6, k + 1):
        extra = copy.deepcopy(data["links"][4])
        extra["name"] = f"extra_joint_{i}"
        extra["dh"]["alpha"] = math.pi / 2 if i == 6 else 0.0
        links.append(extra)
    data["links"] = links
    data["name"] = f"{data['name']}-{k}-joints"
    return robot_from_dict(data, f"<exo5 cut/extended to {k} joints>")


def c_loop_cpu_ns(model, reps: int, runs: int) -> float:
    """ns per forward-dynamics call: ``bench_model``'s C loop (its ``C_LOOP`` source, the package's
    ``write_model_c``, gcc -O2) timed in process CPU time (``CLOCK_PROCESS_CPUTIME_ID`` instead of
    ``CLOCK_MONOTONIC``: preemptions on a shared core are not counted), compiled once, run ``runs``
    times, the fastest run."""
    from exo_verify.symbolic_model.codegen import write_model_c

    fd, n = model.forward_dynamics, model.n
    src = C_LOOP.replace("CLOCK_MONOTONIC", "CLOCK_PROCESS_CPUTIME_ID")
    src = src.replace("N]", f"{n}]").replace("< N;", f"< {n};").replace("% N]", f"% {n}]")
    src = src.replace("IW", str(max(1, fd.sz_iw()))).replace("W]", f"{max(1, fd.sz_w())}]").replace("REPS", str(reps))
    with tempfile.TemporaryDirectory() as tmp:
        write_model_c(model, tmp, "exo_model")
        Path(tmp, "loop.c").write_text(src)
        exe = Path(tmp, "loop")
        subprocess.run(["gcc", "-O2", "-std=gnu99", "-o", str(exe), str(Path(tmp, "loop.c")),
                        str(Path(tmp, "exo_model.c")), "-lm"], check=True)
        return min(float(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()[0])
                   for _ in range(runs))


def model_rows(joints, repeats: int, reps: int) -> list:
    from exo_verify.symbolic_model import build_model

    rows = []
    for k in joints:
        robot = arm_description(k)
        derive = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            model = build_model(robot)
            derive.append(time.perf_counter() - t0)
        counts = model.instruction_counts()
        ns = c_loop_cpu_ns(model, reps, runs=max(5, 2 * repeats))
        fd = counts["forward_dynamics"]
        rows.append({"joints": k, "fd_instructions": fd, "M_instructions": counts["M"],
                     "C_instructions": counts["C"], "G_instructions": counts["G"],
                     "id_instructions": counts["inverse_dynamics"], "derive_s": min(derive),
                     "fd_c_ns_per_call": ns, "ns_per_fd_instruction": ns / fd})
        print(f"{k:2d} {fd:8d} {counts['M']:6d} {counts['C']:6d} {counts['G']:5d} {counts['inverse_dynamics']:6d} "
              f"{min(derive):9.3f} {ns:11.0f} {ns / fd:9.3f}", flush=True)
    return rows


def proof_rows(controller: str, gains: dict, delta: float, families, repeats: int) -> list:
    from exo_verify.lyapunov import family_terms, prove_certificate, search_certificate

    warm = search_certificate(controller, "paper", gains, delta)   # untimed: imports, LP solver start-up
    if warm.found:
        prove_certificate(controller, gains, delta, warm.terms, warm.coefficients)
    rows = []
    for fam in families:
        search_s, proof_s, cs, res, note = [], [], None, None, ""
        for _ in range(repeats):
            t0 = time.perf_counter()
            cs = search_certificate(controller, fam, gains, delta)
            search_s.append(time.perf_counter() - t0)
            if cs.found:
                t0 = time.perf_counter()
                res, note = prove_certificate(controller, gains, delta, cs.terms, cs.coefficients)
                proof_s.append(time.perf_counter() - t0)
        if not cs.found:
            verdict = "not certified"
        else:
            verdict = "proven" if res is not None and res.proven else "numerically verified"
        row = {"family": fam, "terms": len(family_terms(controller, fam)),
               "lp_rounds": (cs.search or {}).get("rounds"), "search_s": min(search_s),
               "proof_boxes": res.n_boxes if res is not None else None,
               "proof_s": min(proof_s) if proof_s else None,
               "margin": float(res.margin) if res is not None else None, "verdict": verdict,
               "note": note if verdict != "proven" else ""}
        rows.append(row)
        print(f"{fam:6s} {row['terms']:5d} {_fmt(row['lp_rounds'], 'd', 6)} {row['search_s']:8.2f} "
              f"{_fmt(row['proof_boxes'], 'd', 8)} {_fmt(row['proof_s'], '.2f', 7)} "
              f"{_fmt(row['margin'], '.3g', 9)}  {verdict}", flush=True)
    return rows


def map_rows(ns, repeats: int) -> list:
    from exo_verify.parallel import default_workers
    from exo_verify.synthesis.region_map import region_map

    rows = []
    for n in ns:
        walls, rmap = [], None
        for _ in range(repeats if n <= 8 else 1):
            t0 = time.perf_counter()
            rmap = region_map(*MAP_ARGS, n, n)
            walls.append(time.perf_counter() - t0)
        jobs = n * n + len(rmap.paper_points)
        counts = rmap.counts()
        proven = sum(v for key, v in counts.items() if key.startswith("proven"))
        row = {"n": n, "grid_points": n * n, "jobs": jobs, "wall_s": min(walls), "s_per_job": min(walls) / jobs,
               "runs": len(walls), "proven_grid_points": proven, "counts": counts, "workers": default_workers(),
               "load_1min": round(os.getloadavg()[0], 2)}
        rows.append(row)
        print(f"{n:3d} {n * n:6d} {jobs:5d} {row['wall_s']:8.2f} {row['s_per_job']:9.3f} {proven:7d} "
              f"{row['load_1min']:6.2f}", flush=True)
    return rows


def _fmt(value, spec: str, width: int) -> str:
    return f"{'-':>{width}s}" if value is None else f"{value:{width}{spec}}"


def _md(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _cell(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def markdown(command: str, figures: dict) -> str:
    m = machine()
    out = [f"Measured with `{command}` ({m['cpu_count']} cores, 1-minute load average "
           f"{figures['load_1min_at_start']} at the start, {m['load_average_1min']} at the end, "
           f"{m['date']}; seconds are minima over {figures['repeats']} repeat(s)).", ""]
    if figures.get("model"):
        out += ["**Model** (shipped exo5 arm cut to k joints, extended to 6 and 7 by copies of its hand link): "
                "CasADi instructions after CSE, derivation seconds, generated C forward dynamics in a tight C loop.",
                "", _md(["joints", "FD instr.", "M", "C", "G", "ID", "derive s", "FD C ns/call", "ns/instr."],
                        [[r["joints"], r["fd_instructions"], r["M_instructions"], r["C_instructions"],
                          r["G_instructions"], r["id_instructions"], f"{r['derive_s']:.3f}",
                          f"{r['fd_c_ns_per_call']:.0f}", f"{r['ns_per_fd_instruction']:.3f}"]
                         for r in figures["model"]]), ""]
    if figures.get("proof"):
        p = figures["proof_joint"]
        out += [f"**Proof** ({p['controller'].upper()}, k1 = {p['gains']['k1']:g}, k2 = {p['gains']['k2']:g}, "
                f"k3 = {p['gains']['k3']:g}, Delta = {p['delta']:g}; paper Table 1 joint 3): search = LP + exchange "
                "+ dense re-check, proof = interval branch and bound.", "",
                _md(["family", "terms", "LP rounds", "search s", "proof boxes", "proof s", "margin", "verdict"],
                    [[r["family"], r["terms"], _cell(r["lp_rounds"], "d"), f"{r['search_s']:.2f}",
                      _cell(r["proof_boxes"], "d"), _cell(r["proof_s"], ".2f"), _cell(r["margin"], ".3g"),
                      r["verdict"]] for r in figures["proof"]]), ""]
    if figures.get("map"):
        w = figures["map"][0]["workers"]
        out += [f"**Map** (`region_map{MAP_ARGS!r}` with n x n points, {w} worker process(es); "
                "jobs = n^2 grid points + 5 paper points).", "",
                _md(["n", "grid points", "jobs", "wall s", "s/job", "proven points", "load (1 min)"],
                    [[r["n"], r["grid_points"], r["jobs"], f"{r['wall_s']:.2f}", f"{r['s_per_job']:.3f}",
                      r["proven_grid_points"], r["load_1min"]] for r in figures["map"]]), ""]
    return "\n".join(out)


def _ints(text: str) -> list:
    return [int(v) for v in text.split(",") if v.strip()]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="under a minute: fewer joints, families, map sizes")
    ap.add_argument("--joints", type=_ints, help="arm sizes, comma list in 1..7 (empty: skip the table)")
    ap.add_argument("--families", help="candidate families, comma list (empty: skip the table)")
    ap.add_argument("--map-n", type=_ints, help="map grid sizes, comma list (empty: skip the table)")
    ap.add_argument("--delta", type=float, default=1.0, help="Delta of the proof table (rad/s^3)")
    ap.add_argument("--repeats", type=int, help="repeats per timing (quick 1, full 3)")
    ap.add_argument("--reps", type=int, default=200_000, help="calls per C loop")
    args = ap.parse_args(argv)
    mode = QUICK if args.quick else FULL
    joints = mode["joints"] if args.joints is None else args.joints
    families = mode["families"] if args.families is None else [f for f in args.families.split(",") if f]
    map_n = mode["map_n"] if args.map_n is None else args.map_n
    repeats = args.repeats or mode["repeats"]
    t_start = time.perf_counter()
    figures = {"mode": "quick" if args.quick else "full", "repeats": repeats,
               "load_1min_at_start": round(os.getloadavg()[0], 2)}
    if joints:
        print("Model: instructions after CSE, derive s, generated C forward dynamics in a C loop")
        print(f"{'k':>2s} {'FD instr':>8s} {'M':>6s} {'C':>6s} {'G':>5s} {'ID':>6s} {'derive s':>9s} "
              f"{'FD ns/call':>11s} {'ns/instr':>9s}")
        figures["model"] = model_rows(joints, repeats, args.reps)
    if families:
        figures["proof_joint"] = {"controller": "dic", "gains": JOINT3, "delta": args.delta,
                                  "source": "paper Table 1 joint 3 (examples/gains/table1_dic.yaml)"}
        print(f"\nProof: DIC joint 3 {JOINT3}, Delta {args.delta:g}")
        print(f"{'family':6s} {'terms':>5s} {'rounds':>6s} {'search s':>8s} {'boxes':>8s} {'proof s':>7s} "
              f"{'margin':>9s}  verdict")
        figures["proof"] = proof_rows("dic", JOINT3, args.delta, families, repeats)
    if map_n:
        print(f"\nMap: region_map{MAP_ARGS!r}, n x n")
        print(f"{'n':>3s} {'points':>6s} {'jobs':>5s} {'wall s':>8s} {'s/job':>9s} {'proven':>7s} {'load':>6s}")
        figures["map"] = map_rows(map_n, repeats)
    figures["total_s"] = time.perf_counter() - t_start
    path = write_figures("growth", figures)
    command = " ".join(["python benchmarks/bench_growth.py", *argv])
    print(f"\ntotal {figures['total_s']:.1f} s; figures written to {path}\n")
    print(markdown(command, figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
